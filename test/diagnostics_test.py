#!/usr/bin/env python3
"""rostest: every status of the estimator is on /diagnostics with the shared level mapping; an
odometry in the wrong frame is rejected and raises the level of the estimator's "inputs" status, of
its rattle/NodeStatus and of its /diagnostics_agg group; after 10 s without rejections they are OK."""
import threading
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rattle.msg import NodeStatus

NODE = "rattle_estimator"


class DiagnosticsTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.diag, self.agg, self.status = {}, {}, None
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag, queue_size=50)
        rospy.Subscriber("/diagnostics_agg", DiagnosticArray, self._on_agg, queue_size=10)
        rospy.Subscriber("rattle/status/estimator", NodeStatus, self._on_status)
        self.odom_pub = rospy.Publisher("rattle/odom", Odometry, queue_size=10)

    def _on_diag(self, m):
        with self.lock:
            for s in m.status:
                self.diag[s.name] = s

    def _on_agg(self, m):
        with self.lock:
            for s in m.status:
                self.agg[s.name] = s

    def _on_status(self, m):
        with self.lock:
            self.status = m

    def wait(self, cond, timeout):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            with self.lock:
                if cond():
                    return True
            time.sleep(0.05)
        return False

    def level(self, name):
        s = self.diag.get(name)
        return None if s is None else ord(s.level) if isinstance(s.level, bytes) else s.level

    def agg_level(self):
        s = self.agg.get("/Rattle/Estimator")
        return None if s is None else ord(s.level) if isinstance(s.level, bytes) else s.level

    def test_bad_input_raises_level(self):
        names = [NODE + ": timing", NODE + ": inputs", NODE + ": state"]
        self.assertTrue(self.wait(lambda: all(n in self.diag for n in names), 20.0),
                        "missing on /diagnostics: %s" % [n for n in names if n not in self.diag])
        self.assertTrue(self.wait(lambda: self.level(NODE + ": inputs") == DiagnosticStatus.OK
                                  and self.agg_level() == DiagnosticStatus.OK
                                  and self.status is not None and self.status.level == NodeStatus.OK, 20.0),
                        "not OK before any bad input: %s %s" % (self.diag.get(NODE + ": inputs"),
                                                                self.agg.get("/Rattle/Estimator")))
        with self.lock:
            state = {kv.key: kv.value for kv in self.diag[NODE + ": state"].values}
            timing = {kv.key: kv.value for kv in self.diag[NODE + ": timing"].values}
        self.assertIn("theta m (kg)", state)
        self.assertIn("NEES window mean (vs simulated truth, 4 dof)", state)
        self.assertIn("deadline (ms)", timing)
        self.assertAlmostEqual(float(timing["deadline (ms)"]), 16.0, places=3)

        bad = Odometry()
        bad.header.stamp = rospy.Time.now()
        bad.header.frame_id = "map"  # the estimator expects "world"
        bad.child_frame_id = "body"
        bad.pose.pose.orientation.w = 1.0
        for _ in range(3):
            self.odom_pub.publish(bad)
            rospy.sleep(0.1)
        self.assertTrue(self.wait(lambda: self.level(NODE + ": inputs") == DiagnosticStatus.WARN, 5.0),
                        "inputs did not turn WARN: %s" % self.diag.get(NODE + ": inputs"))
        with self.lock:
            inputs = {kv.key: kv.value for kv in self.diag[NODE + ": inputs"].values}
        self.assertTrue(any(k.startswith("rejected: rattle/odom: frame") for k in inputs), inputs)
        self.assertTrue(self.wait(lambda: self.status.level == NodeStatus.WARN, 5.0), "NodeStatus not WARN")
        self.assertTrue(self.wait(lambda: self.agg_level() == DiagnosticStatus.WARN, 5.0),
                        "aggregated group not WARN: %s" % self.agg.get("/Rattle/Estimator"))
        # The state itself is unaffected; the level falls back once the rejection is 10 s old.
        self.assertEqual(self.level(NODE + ": state"), DiagnosticStatus.OK)
        self.assertTrue(self.wait(lambda: self.level(NODE + ": inputs") == DiagnosticStatus.OK
                                  and self.status.level == NodeStatus.OK, 20.0), "level did not fall back")


if __name__ == "__main__":
    rospy.init_node("diagnostics_test")
    rostest.rosrun("rattle", "diagnostics", DiagnosticsTest)
