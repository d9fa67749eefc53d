#!/usr/bin/python3
"""rostest (astrobee_profile_mission.test): the mission under the Astrobee timing profile reaches the
goal without collision, and every node's status shows the profile applied: its computer, its factor,
and emulated compute = factor x the compute measured here."""
import os
import sys
import unittest

import rospkg
import rospy
import rostest
import yaml

sys.path.insert(0, os.path.join(rospkg.RosPack().get_path("rattle"), "test", "support"))
import mission_check  # noqa: E402


class AstrobeeProfileMission(unittest.TestCase):
    def test_mission_under_the_astrobee_profile(self):
        s = mission_check.wait_for_summary(rospy.get_param("~summary"), 320.0)
        mission_check.check_mission(self, s)
        with open(rospy.get_param("~timing_profile")) as f:
            profile = yaml.safe_load(f)
        self.assertEqual(s["timing_profile"], "astrobee")
        rows = {r["node"]: r for r in s["timing"]}
        for node in ["estimator", "global_planner", "local_planner", "tube_mpc"]:
            want = profile["nodes"][node]
            r = rows[node]
            self.assertEqual(r["computer"], want["computer"], node)
            self.assertAlmostEqual(r["factor"], want["factor"], places=9, msg=node)
            self.assertGreater(r["cycles"], 0, node)
            # emulated = factor x measured, cycle by cycle, so also in the mean
            self.assertAlmostEqual(r["emulated_mean_ms"], want["factor"] * r["host_mean_ms"],
                                   delta=1e-6 * r["emulated_mean_ms"] + 1e-9, msg=node)
            # the profile's computers are slower than this one: every result really waited
            self.assertGreater(r["emulated_mean_ms"], r["host_mean_ms"], node)


if __name__ == "__main__":
    rospy.init_node("astrobee_profile_mission_test")
    rostest.rosrun("rattle", "astrobee_profile_mission", AstrobeeProfileMission)
