#!/usr/bin/env python3
"""rostest: robot.launch beside a robot's own move_base completes a goal; the expert follows
every goal sent to it; controller and mixer report on /diagnostics."""
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist

from ros_helpers import Recorder, goal_at, navigation_client


class RobotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_robot")
        cls.base = Recorder("cmd_vel", Twist)
        cls.expert = Recorder("expert_move_base/status", GoalStatusArray)
        cls.diagnostics = Recorder("/diagnostics", DiagnosticArray)
        cls.client, cls.waypoints = navigation_client()

    def test_1_a_goal_to_the_robots_move_base_is_reached_through_the_mixer(self):
        a = self.waypoints.poses[0].position
        self.client.send_goal(goal_at(a.x, a.y))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(150.0)), "not reached")
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED,
                         self.client.get_goal_status_text())
        self.assertTrue(any(m.linear.x > 0.1 for _, m in self.base.messages),
                        "the base never drove: the mixer did not forward the navigation")
        self.assertTrue(any(s.status == GoalStatus.ACTIVE for _, m in self.expert.messages
                            for s in m.status_list), "the expert never followed the goal")

    def test_2_the_lab_tools_see_the_stack(self):
        names = {s.name for _, m in self.diagnostics.messages for s in m.status}
        self.assertIn("caa_mi: controller", names)
        self.assertIn("caa_mi: mixer", names)
        self.assertIn("caa_mi_sim: bridge", names)  # the simulation standing in for the robot
        bridge = [s for _, m in self.diagnostics.messages for s in m.status
                  if s.name == "caa_mi_sim: bridge"][-1]
        self.assertIn("real_time_factor", {v.key for v in bridge.values})


if __name__ == "__main__":
    rostest.rosrun("caa_mi_tests", "test_robot", RobotTest)
