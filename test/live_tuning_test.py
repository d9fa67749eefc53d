#!/usr/bin/env python3
"""rostest of live tuning: the local planner's dynamic_reconfigure server starts from
config/local_planner.yaml and the scenario; alpha = -1 is refused (the old value stays and the
rejection is reported on /diagnostics); weighting_mode = none is used from the next plan (its
Gamma is zero where the plan before had Gamma > 0); the tube MPC's and global planner's servers start
from their files and refuse a bad value too."""
import threading
import unittest

import dynamic_reconfigure.client
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import rospy
import rostest
from nav_msgs.msg import Odometry
from rattle.msg import LocalPlanInfo, NodeStatus, ParameterEstimate, Trajectory

from local_planner_test_msgs import START, estimate, global_plan, odometry, wait_for


class LiveTuningTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.infos, self.status, self.inputs = [], None, None
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag, queue_size=50)
        rospy.Subscriber("rattle/local_plan_info", LocalPlanInfo, self._on_info)
        rospy.Subscriber("rattle/status/local_planner", NodeStatus, self._on_status)
        self.odom_pub = rospy.Publisher("rattle/nav_state", Odometry, queue_size=10)
        self.est_pub = rospy.Publisher("rattle/estimate", ParameterEstimate, queue_size=10, latch=True)
        self.plan_pub = rospy.Publisher("rattle/global_plan", Trajectory, queue_size=10, latch=True)
        self.odom_timer = rospy.Timer(rospy.Duration(0.05), lambda _: self.odom_pub.publish(odometry(START)))

    def _on_info(self, m):
        with self.lock:
            self.infos.append(m)

    def _on_status(self, m):
        with self.lock:
            self.status = m

    def test_local_planner_tuning_is_validated_and_used(self):
        client = dynamic_reconfigure.client.Client("local_planner", timeout=30.0)
        c = client.get_configuration(timeout=10.0)
        self.assertAlmostEqual(c["alpha"], 2.2)              # config/local_planner.yaml
        self.assertAlmostEqual(c["gamma0_m"], 50.0)
        self.assertAlmostEqual(c["replan_period"], 12.0)     # its node block
        self.assertEqual(c["weighting_mode"], 1)             # the scenario's: covariance

        c = client.update_configuration({"alpha": -1.0})
        self.assertAlmostEqual(c["alpha"], 2.2, msg="a non-positive alpha must be refused")
        self.assertTrue(wait_for(self.lock, lambda: self._refusal_counted(), 10.0, 0.05),
                        "refused value not reported on /diagnostics: %s" % self.inputs)

        rospy.sleep(0.5)
        self.est_pub.publish(estimate())
        rospy.sleep(0.5)
        self.plan_pub.publish(global_plan())
        self.assertTrue(wait_for(self.lock, lambda: len(self.infos) >= 1, 40.0, 0.05), "no first plan")
        with self.lock:
            first = self.infos[-1]
        self.assertTrue(all(g > 0.0 for g in first.gamma), first.gamma)

        c = client.update_configuration({"weighting_mode": 0, "gamma0_m": 7.0})
        self.assertEqual(c["weighting_mode"], 0)
        self.assertAlmostEqual(c["gamma0_m"], 7.0)
        # A periodic replan may be in flight with the old settings: the plan checked is
        # the first one that starts after the change.
        tuned = rospy.Time.now()
        self.plan_pub.publish(global_plan())  # a new global plan: the next local plan
        later = lambda: [m for m in self.infos if m.header.stamp > tuned]  # noqa: E731
        self.assertTrue(wait_for(self.lock, lambda: len(later()) > 0, 40.0, 0.05), "no plan after tuning")
        with self.lock:
            after = later()[0]
        self.assertEqual(list(after.gamma), [0.0, 0.0, 0.0, 0.0], after.gamma)

    def _on_diag(self, m):
        with self.lock:
            for st in m.status:
                if st.name == "local_planner: inputs":
                    self.inputs = st

    def _refusal_counted(self):
        lvl = None if self.inputs is None else self.inputs.level
        lvl = ord(lvl) if isinstance(lvl, bytes) else lvl
        return (lvl == DiagnosticStatus.WARN
                and any(kv.key.startswith("rejected: live tuning") for kv in self.inputs.values))

    def test_tube_mpc_and_global_planner_servers(self):
        tube = dynamic_reconfigure.client.Client("tube_mpc", timeout=30.0)
        c = tube.get_configuration(timeout=10.0)
        self.assertAlmostEqual(c["q_position"], 100.0)             # config/tube_mpc.yaml
        self.assertAlmostEqual(c["attitude_natural_frequency"], 0.4)
        c = tube.update_configuration({"attitude_damping_ratio": 0.1})  # outside [1/sqrt(2), 2]
        self.assertAlmostEqual(c["attitude_damping_ratio"], 1.0)
        c = tube.update_configuration({"lqr_q_position": 8.0})
        self.assertAlmostEqual(c["lqr_q_position"], 8.0)

        gp = dynamic_reconfigure.client.Client("global_planner", timeout=30.0)
        c = gp.get_configuration(timeout=10.0)
        budget = c["time_budget"]
        self.assertGreater(budget, 0.0)
        c = gp.update_configuration({"time_budget": 0.0})
        self.assertAlmostEqual(c["time_budget"], budget)
        c = gp.update_configuration({"time_budget": 0.75})
        self.assertAlmostEqual(c["time_budget"], 0.75)


if __name__ == "__main__":
    rospy.init_node("live_tuning_test")
    rostest.rosrun("rattle", "live_tuning", LiveTuningTest)
