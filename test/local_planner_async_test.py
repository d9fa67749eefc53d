#!/usr/bin/env python3
"""rostest for the solve-off-the-callback-thread behaviour of rattle_local_planner_node.

Every check is an ordering check against the node's own messages, not a duration: the node
publishes NodeStatus "solving" when a solve starts and "planning"/"fallback" with the plan when it
ends. Inputs are sent between the two (the test config makes the solve last its 3 s budget)."""
import math
import threading
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from rattle.msg import LocalPlanInfo, NodeStatus, ParameterEstimate, Trajectory

from local_planner_test_msgs import START, estimate, global_plan, odometry, wait_for

SHIFT_X = 0.02  # m: odometry moved during the first solve
VAR_M_FIRST, VAR_M_SECOND = 15.0, 12.0  # kg^2: mass variance of the estimate before / during the first solve
DONE = ("planning", "fallback")


class LocalPlannerAsyncTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.RLock()
        self.plans, self.infos, self.statuses = [], [], []
        self.x = START[0]
        self.odom_frame = "world"
        rospy.Subscriber("rattle/local_plan", Trajectory, self._on(self.plans))
        rospy.Subscriber("rattle/local_plan_info", LocalPlanInfo, self._on(self.infos))
        # Each status records how many plans the test had received when it arrived.
        rospy.Subscriber("rattle/status/local_planner", NodeStatus, self._on_status, queue_size=50)
        self.odom_pub = rospy.Publisher("rattle/nav_state", Odometry, queue_size=10)
        self.est_pub = rospy.Publisher("rattle/estimate", ParameterEstimate, queue_size=10, latch=True)
        self.plan_pub = rospy.Publisher("rattle/global_plan", Trajectory, queue_size=10, latch=True)
        self.odom_timer = rospy.Timer(rospy.Duration(0.05), self._publish_odom)

    def _on(self, store):
        def cb(m):
            with self.lock:
                store.append(m)
        return cb

    def _on_status(self, m):
        with self.lock:
            self.statuses.append(m)

    def _odom(self, frame="world"):
        with self.lock:
            x = self.x
        return odometry((x, START[1], START[2]), frame)

    def _publish_odom(self, _):
        self.odom_pub.publish(self._odom())

    def _phases(self):
        """The status sequence from the first 'solving' on, as (status, inputs_rejected)."""
        with self.lock:
            s = [(m.status, m.inputs_rejected) for m in self.statuses]
        first = next((i for i, (st, _) in enumerate(s) if st == "solving"), len(s))
        return s[first:]

    def test_inputs_handled_during_solve_and_replan_after(self):
        rospy.sleep(1.0)
        self.est_pub.publish(estimate(VAR_M_FIRST))
        rospy.sleep(0.5)
        self.plan_pub.publish(global_plan())
        self.assertTrue(wait_for(self.lock, lambda: any(m.status == "solving" for m in self.statuses), 30.0),
                        "no 'solving' status after a global plan")
        rejected_at_start = self._phases()[0][1]

        # While the first solve runs: two bad inputs, a new estimate, moved odometry, a new global plan.
        self.est_pub.publish(estimate(VAR_M_SECOND, mass=float("nan")))
        self.odom_pub.publish(self._odom(frame="map"))
        rospy.sleep(0.2)
        self.est_pub.publish(estimate(VAR_M_SECOND))
        with self.lock:
            self.x = START[0] + SHIFT_X
        rospy.sleep(0.3)  # a few odometry messages at the new position
        self.plan_pub.publish(global_plan(speed=0.012))
        with self.lock:
            in_flight = len(self.plans) == 0 and all(m.status not in DONE for m in self.statuses)
        self.assertTrue(in_flight, "the first solve ended before the inputs were sent (inconclusive)")

        # The first solve ends: its status already counts the rejections made during it, so the
        # callbacks ran while it was solving (a node solving in its callback thread would count
        # them only after publishing).
        self.assertTrue(wait_for(self.lock, lambda: len(self.plans) >= 1 and len(self.infos) >= 1, 60.0), "no first plan")
        self.assertTrue(wait_for(self.lock, lambda: any(st in DONE for st, _ in self._phases()), 10.0), "no status with plan")
        phases = self._phases()
        first_done = next(p for p in phases if p[0] in DONE)
        self.assertGreaterEqual(first_done[1], rejected_at_start + 2,
                                "rejections during the solve not counted when it ended: %s" % phases)
        with self.lock:
            plan1, info1 = self.plans[0], self.infos[0]
        # The first solve used the snapshot taken when it started.
        self.assertAlmostEqual(info1.prior_variance[0], VAR_M_FIRST, places=9)
        self.assertAlmostEqual(plan1.points[0].position.x, START[0], places=6)

        # The global plan received during the solve: a re-plan right after (the timer first fires at 12 s),
        # with the newest estimate and odometry.
        self.assertTrue(wait_for(self.lock, lambda: len(self.plans) >= 2 and len(self.infos) >= 2, 60.0), "no re-plan")
        with self.lock:
            plan2, info2 = self.plans[1], self.infos[1]
        self.assertEqual(info2.plan_id, plan1.plan_id + 1)
        self.assertAlmostEqual(info2.prior_variance[0], VAR_M_SECOND, places=9)
        self.assertAlmostEqual(plan2.points[0].position.x, START[0] + SHIFT_X, places=6)
        self.assertTrue(math.isfinite(info2.fisher_diag[0]))
        self.assertTrue(wait_for(self.lock, lambda: [st for st, _ in self._phases()].count("solving") >= 2, 10.0))
        order = [st for st, _ in self._phases()]
        self.assertEqual(order[0], "solving")
        self.assertIn(order[1], DONE)
        self.assertEqual(order[2], "solving", order)


if __name__ == "__main__":
    rospy.init_node("local_planner_async_test")
    rostest.rosrun("rattle", "local_planner_async", LocalPlannerAsyncTest)
