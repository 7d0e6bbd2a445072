#!/usr/bin/env python3
"""rostest: robot.launch beside a robot's own move_base completes a goal; the expert follows
every goal sent to it; controller and mixer report on /diagnostics."""
import time
import unittest

import rospy
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist

from ros_helpers import Recorder, goal_at, navigation_client, run_suite


class RobotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_robot")
        cls.base = Recorder("cmd_vel", Twist)
        cls.expert = Recorder("expert_move_base/status", GoalStatusArray)
        cls.diagnostics = Recorder("/diagnostics", DiagnosticArray)
        cls.client, cls.waypoints = navigation_client()

    def test_a_goal_to_the_robots_move_base_is_reached_through_the_mixer(self):
        start = time.monotonic()
        a = self.waypoints.poses[0].position
        self.client.send_goal(goal_at(a.x, a.y))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(150.0)), "not reached")
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED,
                         self.client.get_goal_status_text())
        self.assertTrue(any(m.linear.x > 0.1 for _, m in self.base.since(start)),
                        "the base never drove: the mixer did not forward the navigation")
        self.assertTrue(any(s.status == GoalStatus.ACTIVE for _, m in self.expert.since(start)
                            for s in m.status_list), "the expert never followed the goal")

    def test_the_lab_tools_see_the_stack(self):
        # The simulation's bridge stands in for the robot's own driver.
        wanted = {"caa_mi: controller", "caa_mi: mixer", "caa_mi_sim: bridge"}
        self.diagnostics.wait_for(lambda m: wanted <= self._names(), 10.0)
        self.assertEqual(wanted - self._names(), set(), "not on /diagnostics")
        bridge = [s for _, m in self.diagnostics.messages for s in m.status
                  if s.name == "caa_mi_sim: bridge"][-1]
        self.assertIn("real_time_factor", {v.key for v in bridge.values})

    def _names(self):
        return {s.name for _, m in self.diagnostics.messages for s in m.status}


if __name__ == "__main__":
    run_suite("test_robot", RobotTest)
