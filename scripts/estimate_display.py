#!/usr/bin/env python3
"""rviz display of what RATTLE learns: the estimate theta = [m, Ixx, Iyy, Izz] with 1 sigma and, in
simulation, the truth; the current Gamma of the local planner and which of its weights are off; the
tube's Z half-widths around the nominal state. Publishes text markers (visualization_msgs/MarkerArray)
on rattle/estimate_markers, anchored beside the robot, at 2 Hz.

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


def load_truth(scenario_file):
    """[m, Ixx, Iyy, Izz] of the simulated robot, or None."""
    if not scenario_file:
        return None
    with open(scenario_file) as f:
        sc = yaml.safe_load(f)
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
            s += "  (true %.4g, error %+.1f %%, %.1f sigma)" % (truth[i], 100.0 * err / truth[i],
                                                                abs(err) / sigma if sigma > 0 else float("inf"))
        lines.append(s)
        within.append(ok)
    return lines, within


def gamma_line(info):
    off = [n for n, g in zip(NAMES, info.gamma) if g == 0.0]
    return "Gamma = [%s]  off: %s" % (", ".join("%.3g" % g for g in info.gamma), ", ".join(off) if off else "none")


def tube_line(st):
    z = st.z_position
    return "tube Z half-widths: position [%.1f %.1f %.1f] mm, velocity [%.2f %.2f %.2f] mm/s" % (
        1e3 * z[0], 1e3 * z[1], 1e3 * z[2], 1e3 * st.z_velocity[0], 1e3 * st.z_velocity[1], 1e3 * st.z_velocity[2])


class EstimateDisplay:
    def __init__(self):
        self.truth = load_truth(rospy.get_param("~scenario", ""))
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
        m.pose.position = Point(self.pose.x, self.pose.y, self.pose.z + z)
        m.scale.z = 0.045
        m.color.r, m.color.g, m.color.b = color
        m.color.a = 1.0
        m.text = text
        return m

    def _publish(self, _):
        with self.lock:
            if self.pose is None or self.est is None:
                return
            lines, within = estimate_lines(self.est, self.truth)
            arr = MarkerArray()
            top = 0.55
            arr.markers.append(self._text(0, "RATTLE estimate" + (" (truth: simulation)" if self.truth else ""),
                                          top, (1.0, 1.0, 1.0)))
            for i, (s, ok) in enumerate(zip(lines, within)):
                arr.markers.append(self._text(1 + i, s, top - 0.06 * (i + 1), (0.3, 1.0, 0.3) if ok else (1.0, 0.6, 0.2)))
            g = gamma_line(self.info) if self.info is not None else "Gamma: no local plan yet"
            arr.markers.append(self._text(5, g, top - 0.06 * 5, (0.4, 0.8, 1.0)))
            t = tube_line(self.tube) if self.tube is not None else "tube: no status yet"
            arr.markers.append(self._text(6, t, top - 0.06 * 6, (1.0, 0.6, 0.0)))
        self.pub.publish(arr)


if __name__ == "__main__":
    rospy.init_node("estimate_display")
    EstimateDisplay()
    rospy.spin()
