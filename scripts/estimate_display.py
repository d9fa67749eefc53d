#!/usr/bin/env python3
"""rviz display of what RATTLE learns: the estimate theta = [m, Ixx, Iyy, Izz] with 1 sigma and, in
simulation, the truth; the current Gamma of the local planner and which of its weights are off; the
tube's Z half-widths around the nominal state. Publishes text markers (visualization_msgs/MarkerArray)
on rattle/estimate_markers at 2 Hz, above the scenario's planning volume (or above the robot).

Parameters: ~scenario (its truth block, else the robot file's inertial block, is the truth shown;
empty: no truth), ~rate (Hz, default 2)."""
import math
import os
import threading

import rospy
import yaml
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
from rattle.msg import LocalPlanInfo, ParameterEstimate, TubeStatus
from visualization_msgs.msg import Marker, MarkerArray

NAMES = ("m", "Ixx", "Iyy", "Izz")
UNITS = ("kg", "kg m^2", "kg m^2", "kg m^2")


def load_scenario(scenario_file):
    if not scenario_file:
        return None
    with open(scenario_file) as f:
        return yaml.safe_load(f)


def text_anchor(sc):
    """Beyond the planning volume's far +x side at its top (world frame): above the scene in the
    view of config/rattle.rviz. None without bounds."""
    try:
        lo, hi = sc["world"]["bounds"]["min"], sc["world"]["bounds"]["max"]
        return (hi[0] + 0.6, 0.5 * (lo[1] + hi[1]), hi[2])
    except (KeyError, TypeError, IndexError):
        return None


def load_truth(scenario_file, sc):
    """[m, Ixx, Iyy, Izz] of the simulated robot, or None."""
    if sc is None:
        return None
    block = sc.get("truth")
    if block is None:
        robot_file = os.path.join(os.path.dirname(scenario_file), sc["robot_file"])
        with open(robot_file) as f:
            block = yaml.safe_load(f)["inertial"]
    return [float(block["mass"])] + [float(v) for v in block["inertia_diag"]]


def estimate_lines(est, truth):
    """One text line per parameter: value +- 1 sigma (truth, error in sigmas); and whether each is within 1 sigma."""
    values = [est.mass] + list(est.inertia)
    lines, within = [], []
    for i, (n, u) in enumerate(zip(NAMES, UNITS)):
        sigma = math.sqrt(max(0.0, est.covariance[5 * i]))
        s = "%s = %.4g +- %.2g %s" % (n, values[i], sigma, u)
        ok = True
        if truth is not None:
            err = values[i] - truth[i]
            ok = abs(err) <= sigma
            s += " | true %.4g (%+.1f %%, %.1f sigma)" % (truth[i], 100.0 * err / truth[i],
                                                                abs(err) / sigma if sigma > 0 else float("inf"))
        lines.append(s)
        within.append(ok)
    return lines, within


def gamma_line(info):
    off = [n for n, g in zip(NAMES, info.gamma) if g == 0.0]
    return "Gamma = [%s]  off: %s" % (", ".join("%.3g" % g for g in info.gamma), ", ".join(off) if off else "none")


def tube_line(st):
    z = st.z_position
    return "tube Z half-widths: r [%.1f %.1f %.1f] mm, v [%.2f %.2f %.2f] mm/s" % (
        1e3 * z[0], 1e3 * z[1], 1e3 * z[2], 1e3 * st.z_velocity[0], 1e3 * st.z_velocity[1], 1e3 * st.z_velocity[2])


class EstimateDisplay:
    def __init__(self):
        scenario_file = rospy.get_param("~scenario", "")
        sc = load_scenario(scenario_file)
        self.truth = load_truth(scenario_file, sc)
        self.anchor = text_anchor(sc) if sc else None
        self.lock = threading.Lock()
        self.est = self.info = self.tube = self.pose = None
        self.frame = "world"
        self.pub = rospy.Publisher("rattle/estimate_markers", MarkerArray, queue_size=2, latch=True)
        rospy.Subscriber("rattle/estimate", ParameterEstimate, self._store("est"))
        rospy.Subscriber("rattle/local_plan_info", LocalPlanInfo, self._store("info"))
        rospy.Subscriber("rattle/tube_mpc/status", TubeStatus, self._store("tube"))
        rospy.Subscriber("rattle/ground_truth", Odometry, self._on_pose, queue_size=1)
        rate = float(rospy.get_param("~rate", 2.0))
        self.timer = rospy.Timer(rospy.Duration(1.0 / rate), self._publish)

    def _store(self, name):
        def cb(m):
            with self.lock:
                setattr(self, name, m)
        return cb

    def _on_pose(self, m):
        with self.lock:
            self.pose = m.pose.pose.position
            self.frame = m.header.frame_id or self.frame

    def _text(self, i, text, z, color):
        m = Marker()
        m.header.frame_id = self.frame
        m.ns = "estimate"
        m.id = i
        m.type = Marker.TEXT_VIEW_FACING
        m.action = Marker.ADD
        m.pose.orientation.w = 1.0
        if self.anchor is not None:
            m.pose.position = Point(self.anchor[0], self.anchor[1], self.anchor[2] + z)
        else:
            m.pose.position = Point(self.pose.x, self.pose.y, self.pose.z + 0.6 + z)
        m.scale.z = 0.075
        m.color.r, m.color.g, m.color.b = color
        m.color.a = 1.0
        m.text = text
        return m

    def _publish(self, _):
        with self.lock:
            if self.pose is None or self.est is None:
                return
            lines, within = estimate_lines(self.est, self.truth)
            g = gamma_line(self.info) if self.info is not None else "Gamma: no local plan yet"
            t = tube_line(self.tube) if self.tube is not None else "tube: no status yet"
            title = "RATTLE estimate theta +- 1 sigma" + (" (truth: simulation)" if self.truth else "")
            # One multi-line text: the lines keep their spacing from any view direction.
            color = (0.3, 1.0, 0.3) if all(within) else (1.0, 0.7, 0.2)
            arr = MarkerArray()
            arr.markers.append(self._text(0, "\n".join([title] + lines + [g, t]), 0.0, color))
        self.pub.publish(arr)


if __name__ == "__main__":
    rospy.init_node("estimate_display")
    EstimateDisplay()
    rospy.spin()
