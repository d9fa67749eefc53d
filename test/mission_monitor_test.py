#!/usr/bin/python3
"""rostest (mission_monitor.test): the mission monitor's summary.json has the in-process runner's
names, with values computed from synthetic topics whose answers are known, and nulls (no crash)
for topics that never arrive. Also checks the monitor's clearance against closed-form cases."""
import json
import math
import os
import shutil
import sys
import time
import unittest

import rospkg
import rospy
import rostest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rattle.msg import (EllipsoidObstacle, EllipsoidObstacleArray, LocalPlanInfo, NodeStatus, ParameterEstimate,
                        Trajectory, TrajectoryPoint, TubeStatus)

sys.path.insert(0, os.path.join(rospkg.RosPack().get_path("rattle"), "scripts"))
import mission_monitor  # noqa: E402

# The runner's fields (rattle_mission/src/runner.cpp toJson) and the per-plan ones.
RUNNER_FIELDS = ["scenario", "seed", "runner", "weighting", "goal_reached", "time_to_goal_s", "final_position_error_m",
                 "min_clearance_m", "collisions", "left_bounds", "global_plans", "local_plans", "local_plan_status",
                 "fuel_Ns", "torque_impulse_Nms", "truth", "estimate", "sigma", "nees", "time_to_precision_s",
                 "gamma_on_s", "mission_time_s", "wall_time_s", "max_z_extent_m", "max_bound_excursion_m",
                 "max_bound_excursion_t_s", "plans"]
PLAN_FIELDS = ["t", "status", "gamma", "prior_variance", "predicted_variance", "achieved_variance", "achieved_at_s",
               "complete", "iterations", "solve_time_s"]
ROS_EXTRA = ["node_status", "true_trajectory_length_m", "scenario_file", "final_position_m", "first_sample_s"]

T0 = 100.0  # absolute stamp of the first ground-truth sample
START = (10.8, -9.6, 4.8)
GOAL = (10.8, -7.75, 5.2)
WALL_1 = (10.3, -8.5, 4.9)  # semi-axes (0.5, 0.05, 2.0): centre 0.05 inside its thinnest axis
ASTRONAUT = (11.4, -8.3, 4.7)  # semi-axes (0.2, 0.2, 0.6), inserted at t = 60 s
TRUTH = [9.583788668, 0.153427995, 0.14271405, 0.162302759]
PRIOR = [15.0, 0.005, 0.005, 0.005]
ALPHA, FLOOR = 2.2, [0.03, 1.0e-4, 1.0e-4, 1.0e-4]  # config/local_planner.yaml


def position(k):
    """True position at t = 0.1 k."""
    if k == 100:
        return (11.3, -9.6, 4.8)  # 0.1 m beyond bounds.max x
    if k == 200:
        return WALL_1
    if k in (500, 650):
        return ASTRONAUT  # 0.2 m beyond bounds.max x; inside the astronaut only after t = 60 s
    return GOAL if k >= 300 else START


def variance(t):
    e = math.exp(-t / 10.0)
    return [PRIOR[0] * e, PRIOR[1] * e, PRIOR[2] * e, PRIOR[3]]  # Izz never reaches its precision


def covariance(t):
    v = variance(t)
    c = 0.1 * math.sqrt(v[0] * v[1])
    P = [[v[i] if i == j else 0.0 for j in range(4)] for i in range(4)]
    P[0][1] = P[1][0] = c
    return P


# The z axis' set Z in the tube's status: (position errors, velocity errors) of its vertices.
Z_POLYGON = ([0.01, 0.0, -0.01, 0.0], [0.0, 0.02, 0.0, -0.02])
# What the monitor writes beside summary.json at the end of a run (run_report.py).
REPORT_FILES = ["report.md", "timing.md", "geometry.json", "fig_a_estimates.png", "fig_b_information.png",
                "fig_c_tube.png", "fig_d_path.png", "fig_f_compute.png"]

PLANS = [  # (t, plan_id, source, status, gamma)
    (20.0, 1, "local", "solved", [50.0, 20.0, 20.0, 20.0]),
    (32.0, 2, "local", "solved_acceptable", [50.0, 0.0, 0.0, 0.0]),
    (38.0, 3, "fallback", "failed_no_feasible", [0.0, 0.0, 0.0, 0.0]),
    (40.0, 4, "local", "solved", [0.0, 0.0, 0.0, 0.0]),
    (64.0, 5, "local", "solved", [1.0, 0.0, 0.0, 0.0]),
]


def strict_load(path):
    def bad(c):
        raise ValueError("non-JSON constant %s" % c)
    with open(path) as f:
        return json.loads(f.read(), parse_constant=bad)


class MissionMonitorTest(unittest.TestCase):
    def test_clearance_matches_closed_forms(self):
        E = mission_monitor.Ellipsoid
        s = E("s", (1, 2, 3), (0.5, 0.5, 0.5))
        for p in [(2, 2, 3), (1, 2, 3.2), (5, -1, 0)]:
            self.assertAlmostEqual(s.signed_distance(p), math.dist(p, (1, 2, 3)) - 0.5, places=12)
        w = E("w", WALL_1, (0.5, 0.05, 2.0))
        self.assertAlmostEqual(w.signed_distance((10.3, -8.3, 4.9)), 0.15, places=12)
        self.assertAlmostEqual(w.signed_distance(WALL_1), -0.05, places=12)
        q = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))  # 90 deg about z: x and y axes swap
        r = E("r", (0, 0, 0), (0.5, 0.05, 2.0), q)
        self.assertAlmostEqual(r.signed_distance((0.2, 0.0, 0.0)), 0.15, places=12)
        self.assertAlmostEqual(r.signed_distance((0.0, 0.7, 0.0)), 0.2, places=12)
        e = E("e", (0, 0, 0), (0.6, 0.3, 0.2), (0.1, 0.2, 0.3, 0.9))
        for p in [(0.7, 0.4, 0.1), (0.1, 0.1, 0.05), (-0.3, 0.5, -0.4)]:
            self.assertLessEqual(e.box_distance(p), abs(e.signed_distance(p)) + 1e-12)

    def test_time_origin(self):
        sc = mission_monitor.load_scenario(os.path.join(rospkg.RosPack().get_path("rattle"),
                                                        "config/scenarios/iss_two_walls.yaml"))
        lp = {"alpha": ALPHA, "variance_floor": FLOOR, "horizon_s": 12.0}
        for origin, first, want_t0 in [("auto", 8.8, 0.0), ("auto", 0.016, 0.0), ("auto", 1.7e9, 1.7e9),
                                       ("first_sample", 8.8, 8.8), ("5", 8.8, 5.0)]:
            r = mission_monitor.MissionRecord(sc, lp, time_origin=origin)
            r.add_truth(first, START, (0.0, 0.0, 0.0))
            r.add_truth(first + 1.0, START, (0.0, 0.0, 0.0))
            s = r.summary()
            self.assertAlmostEqual(s["first_sample_s"], first - want_t0, places=6, msg=origin)
            self.assertAlmostEqual(s["mission_time_s"], first + 1.0 - want_t0, places=6, msg=origin)

    def test_at_rest_in_goal_as_the_runner_stops(self):
        sc = mission_monitor.load_scenario(os.path.join(rospkg.RosPack().get_path("rattle"),
                                                        "config/scenarios/iss_two_walls.yaml"))
        r = mission_monitor.MissionRecord(sc, {"alpha": ALPHA, "variance_floor": FLOOR, "horizon_s": 12.0})
        r.add_global_plan(1.0, 1, 4.0)  # ends at t = 5 s
        for k in range(71):
            v = (0.05, 0.0, 0.0) if k == 20 else (0.0, 0.0, 0.0)  # moving at t = 2 s
            r.add_truth(0.1 * k, GOAL, v)
        self.assertAlmostEqual(r.at_rest_in_goal_for(), 2.0, places=6)  # counted from the plan's end
        r.add_truth(7.1, START, (0.0, 0.0, 0.0))
        self.assertIsNone(r.at_rest_in_goal_for())

    def test_summary_from_topics(self):
        rospy.init_node("mission_monitor_test")
        base = rospy.get_param("~base")
        q = dict(queue_size=5000)
        pub = {
            "truth": rospy.Publisher("/rattle/ground_truth", Odometry, **q),
            "partial": rospy.Publisher("/partial/rattle/ground_truth", Odometry, **q),
            "wrench": rospy.Publisher("/rattle/wrench_applied", WrenchStamped, **q),
            "estimate": rospy.Publisher("/rattle/estimate", ParameterEstimate, **q),
            "info": rospy.Publisher("/rattle/local_plan_info", LocalPlanInfo, **q),
            "global": rospy.Publisher("/rattle/global_plan", Trajectory, **q),
            "local": rospy.Publisher("/rattle/local_plan", Trajectory, **q),
            "tube": rospy.Publisher("/rattle/tube_mpc/status", TubeStatus, **q),
            "obstacles": rospy.Publisher("/rattle/obstacles", EllipsoidObstacleArray, **q),
            "status": rospy.Publisher("/rattle/status/sim", NodeStatus, **q),
        }
        deadline = time.monotonic() + 40.0
        while time.monotonic() < deadline and not all(p.get_num_connections() >= 1 for p in pub.values()):
            time.sleep(0.1)
        missing = [k for k, p in pub.items() if p.get_num_connections() < 1]
        self.assertFalse(missing, "monitor did not subscribe to %s" % missing)
        time.sleep(0.5)

        stamp = lambda t: rospy.Time.from_sec(T0 + t)  # noqa: E731
        st = NodeStatus(node="sim", status="commanded", cycles=3, host_compute_mean_ms=0.02, host_compute_max_ms=0.3,
                        compute_mean_ms=0.02, compute_factor=1.0)
        pub["status"].publish(st)
        extra = EllipsoidObstacleArray()
        extra.header.stamp = stamp(5.0)
        extra.header.frame_id = "world"
        o = EllipsoidObstacle(id="far_away")
        o.center.x, o.center.y, o.center.z = 0.0, 0.0, 0.0
        o.semi_axes.x = o.semi_axes.y = o.semi_axes.z = 0.1
        o.orientation.w = 1.0
        extra.obstacles.append(o)
        pub["obstacles"].publish(extra)
        tube = TubeStatus()
        tube.z_position = [0.03, 0.04, 0.0]
        tube.header.stamp = stamp(1.0)
        tube.mass_sigma = 0.5
        tube.z_polygon[2].position = list(Z_POLYGON[0])
        tube.z_polygon[2].velocity = list(Z_POLYGON[1])
        pub["tube"].publish(tube)
        tube.header.stamp = stamp(2.0)
        pub["tube"].publish(tube)  # sigma_m unchanged: the same set
        g = Trajectory(source="global", plan_id=1)
        g.header.stamp = stamp(20.0)
        g.points = [TrajectoryPoint(time_from_start=rospy.Duration(0.0)),
                    TrajectoryPoint(time_from_start=rospy.Duration(5.0))]
        g.points[0].position.x, g.points[1].position.x = START[0], START[0] + 0.5
        pub["global"].publish(g)
        pub["global"].publish(g)  # the same plan again (latched repeat): one plan
        for source in ("local", "fallback"):  # only flown local plans are drawn
            lp = Trajectory(source=source, plan_id=1)
            lp.header.stamp = stamp(20.0)
            lp.points = [TrajectoryPoint(time_from_start=rospy.Duration(0.1 * k)) for k in range(41)]
            pub["local"].publish(lp)
        time.sleep(0.5)
        for t, pid, source, status, gamma in PLANS + [PLANS[0]]:
            m = LocalPlanInfo(plan_id=pid, source=source, status=status, gamma=gamma, iterations=30,
                              solve_time_ms=150.0)
            m.header.stamp = stamp(t)
            m.prior_variance = variance(t)
            m.predicted_variance = [0.5 * v for v in variance(t)]
            pub["info"].publish(m)
        time.sleep(0.5)
        tube.z_position = [0.3, 0.4, 0.0]  # after the last plan: not a plan's extent
        tube.header.stamp = stamp(40.0)
        tube.mass_sigma = 0.1  # a new set
        pub["tube"].publish(tube)

        for k in range(701):
            t = 0.1 * k
            e = ParameterEstimate(mass=1.01 * TRUTH[0], inertia=[1.01 * x for x in TRUTH[1:]])
            e.header.stamp = stamp(t)
            e.covariance = [x for row in covariance(t) for x in row]
            pub["estimate"].publish(e)
            w = WrenchStamped()
            w.header.stamp = stamp(t)
            w.wrench.force.x, w.wrench.force.y = 0.03, 0.04
            w.wrench.torque.z = 0.01
            pub["wrench"].publish(w)
            time.sleep(0.002)
        time.sleep(1.0)
        for k in range(701):
            m = Odometry()
            m.header.stamp = stamp(0.1 * k)
            m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = position(k)
            pub["truth"].publish(m)
            time.sleep(0.001)
        for k in range(11):
            m = Odometry()
            m.header.stamp = rospy.Time.from_sec(0.1 * k)
            m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = START
            pub["partial"].publish(m)
            time.sleep(0.01)

        files = [os.path.join(base, d, "summary.json") for d in ("full", "partial", "empty")]
        files += [os.path.join(base, "full", f) for f in REPORT_FILES]
        deadline = time.monotonic() + 90.0
        while time.monotonic() < deadline and not all(os.path.exists(f) for f in files):
            time.sleep(0.5)
        for f in files:
            self.assertTrue(os.path.exists(f), "%s not written" % f)
        full, partial, empty = (strict_load(f) for f in files[:3])
        try:
            self.check_full(full)
            self.check_report(os.path.join(base, "full"))
            self.check_partial(partial)
            self.check_empty(empty)
        finally:
            shutil.rmtree(base, ignore_errors=True)

    def check_names(self, s):
        for k in RUNNER_FIELDS + ROS_EXTRA:
            self.assertIn(k, s)
        self.assertEqual(s["runner"], "ros")
        self.assertEqual(s["scenario"], "iss_astronaut_replan")
        for p in s["plans"]:
            for k in PLAN_FIELDS:
                self.assertIn(k, p)

    def check_full(self, s):
        self.check_names(s)
        A = self.assertAlmostEqual
        self.assertEqual(s["seed"], 1)
        self.assertEqual(s["weighting"], "covariance")
        self.assertTrue(s["goal_reached"])
        A(s["time_to_goal_s"], 30.0, places=6)
        A(s["final_position_error_m"], 0.0, places=9)
        A(s["mission_time_s"], 70.0, places=6)
        A(s["first_sample_s"], 0.0, places=9)  # stamps from 100 s: not the sim's clock, the first sample is 0
        # inside the astronaut (0.2 m inside its smallest axis) once it is there; the wall earlier
        A(s["min_clearance_m"], -0.35, places=9)
        self.assertEqual(s["collisions"], 2)
        self.assertTrue(s["left_bounds"])
        A(s["max_bound_excursion_m"], 0.2, places=9)
        A(s["max_bound_excursion_t_s"], 50.0, places=6)
        self.assertEqual(s["global_plans"], 1)
        self.assertEqual(s["local_plans"], 5)
        self.assertEqual(s["local_plan_status"], {"solved": 3, "solved_acceptable": 1, "failed_no_feasible": 1})
        A(s["fuel_Ns"], 0.05 * 70.0 + 0.05 / 62.5, places=6)
        A(s["torque_impulse_Nms"], 0.01 * 70.0 + 0.01 / 62.5, places=6)
        A(s["max_z_extent_m"], 0.05, places=9)
        for i in range(4):
            A(s["truth"][i], TRUTH[i], places=9)
            A(s["estimate"][i], 1.01 * TRUTH[i], places=9)
        v = variance(70.0)
        for i in range(4):
            A(s["sigma"][i], math.sqrt(v[i]), places=9)
        # NEES with the m-Ixx correlation: 2x2 block inverse plus the diagonal rest
        err = [0.01 * x for x in TRUTH]
        P = covariance(70.0)
        a, b, c = P[0][0], P[1][1], P[0][1]
        nees = (b * err[0] ** 2 - 2 * c * err[0] * err[1] + a * err[1] ** 2) / (a * b - c * c)
        nees += err[2] ** 2 / P[2][2] + err[3] ** 2 / P[3][3]
        self.assertAlmostEqual(s["nees"] / nees, 1.0, places=6)
        # first 10 Hz sample with variance <= alpha floor; Izz never
        for i in range(3):
            k = next(k for k in range(701) if variance(0.1 * k)[i] <= ALPHA * FLOOR[i])
            A(s["time_to_precision_s"][i], 0.1 * k, places=6)
        self.assertIsNone(s["time_to_precision_s"][3])
        for i, want in enumerate([24.0, 12.0, 12.0, 12.0]):
            A(s["gamma_on_s"][i], want, places=6)
        plans = s["plans"]
        self.assertEqual([p["status"] for p in plans], [p[3] for p in PLANS])
        for p, (t, _, source, status, gamma) in zip(plans, PLANS):
            A(p["t"], t, places=6)
            self.assertEqual(p["gamma"], gamma)
            for i in range(4):
                A(p["prior_variance"][i], variance(t)[i], places=12)
                A(p["predicted_variance"][i], 0.5 * variance(t)[i], places=12)
            self.assertEqual(p["iterations"], 30)
            A(p["solve_time_s"], 0.15, places=9)
        # (achieved at, complete): horizon end, replaced early, fallback, horizon end, mission end
        want = [(32.0, True), (38.0, False), (None, False), (52.0, True), (70.0, False)]
        for p, (at, complete) in zip(plans, want):
            self.assertEqual(p["complete"], complete, p)
            if at is None:
                self.assertIsNone(p["achieved_at_s"])
                self.assertIsNone(p["achieved_variance"])
            else:
                A(p["achieved_at_s"], at, places=6)
                for i in range(4):
                    A(p["achieved_variance"][i], variance(at)[i], places=12)
        self.assertIn("sim", s["node_status"])
        self.assertGreater(s["true_trajectory_length_m"], 0.0)

    def check_report(self, folder):
        """geometry.json has the plans' paths and the tube's sets; report.md names the run and its figures."""
        geo = strict_load(os.path.join(folder, "geometry.json"))
        self.assertEqual(len(geo["global_plans"]), 1)  # the latched repeat is the same plan
        g = geo["global_plans"][0]
        self.assertAlmostEqual(g["t"], 20.0, places=6)
        self.assertEqual([p[0] for p in g["points"]], [START[0], START[0] + 0.5])
        self.assertEqual(len(geo["local_plans"]), 1)  # the fallback is not drawn
        self.assertEqual(len(geo["local_plans"][0]["points"]), 41)
        self.assertEqual([z["mass_sigma_kg"] for z in geo["tube_z"]], [0.5, 0.1])
        self.assertAlmostEqual(geo["tube_z"][0]["t"], 1.0, places=6)
        self.assertAlmostEqual(geo["tube_z"][1]["t"], 40.0, places=6)
        self.assertEqual(geo["tube_z"][0]["vertices"], [list(v) for v in zip(*Z_POLYGON)])
        self.assertIn("far_away", [o["id"] for o in geo["obstacles"]])
        with open(os.path.join(folder, "report.md")) as f:
            md = f.read()
        self.assertIn("# Mission iss_astronaut_replan", md)
        for name in REPORT_FILES:
            if name.endswith(".png"):
                self.assertIn("](%s)" % name, md)
        self.assertIn("| 20 | local | solved | 50, 20, 20, 20 |", md)

    def check_partial(self, s):
        self.check_names(s)
        self.assertEqual(s["seed"], 7)  # the monitor's overrides
        self.assertEqual(s["weighting"], "none")
        self.assertAlmostEqual(s["mission_time_s"], 1.0, places=6)
        self.assertFalse(s["goal_reached"])
        self.assertIsNone(s["time_to_goal_s"])
        self.assertGreater(s["min_clearance_m"], 0.0)
        self.assertEqual(s["collisions"], 0)
        self.assertFalse(s["left_bounds"])
        for k in ["fuel_Ns", "torque_impulse_Nms", "estimate", "sigma", "nees", "max_z_extent_m"]:
            self.assertIsNone(s[k], k)
        self.assertEqual(s["time_to_precision_s"], [None] * 4)
        self.assertEqual(s["gamma_on_s"], [0.0] * 4)
        self.assertEqual((s["global_plans"], s["local_plans"], s["plans"]), (0, 0, []))

    def check_empty(self, s):
        self.check_names(s)
        self.assertEqual(s["seed"], 1)
        self.assertEqual(s["weighting"], "covariance")
        self.assertFalse(s["goal_reached"])
        for k in ["time_to_goal_s", "final_position_error_m", "min_clearance_m", "collisions", "left_bounds",
                  "fuel_Ns", "estimate", "sigma", "nees", "mission_time_s", "max_bound_excursion_m"]:
            self.assertIsNone(s[k], k)
        self.assertEqual(s["plans"], [])


if __name__ == "__main__":
    rostest.rosrun("rattle", "mission_monitor_test", MissionMonitorTest)
