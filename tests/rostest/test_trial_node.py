#!/usr/bin/env python3
"""rostest: sim + navigation + mixer + controller, wired as in a trial: a goal clicked in
autonomy is driven to through the mixer, the expert shadows it, the controller evaluates
(the MI rules, with no webcam), and stop cancels the goal on both navigations."""
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from caa_mi_msgs.msg import ControllerDiagnostics, LoaRequest, LoaState
from std_msgs.msg import UInt32

from ros_helpers import Recorder, goal_at, navigation_client


class TrialTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_trial")
        cls.diagnostics = Recorder("mi_controller/diagnostics", ControllerDiagnostics)
        cls.expert_status = Recorder("expert_move_base/status", GoalStatusArray)
        cls.loa = Recorder("loa_state", LoaState)
        cls.client, cls.waypoints = navigation_client()
        rospy.sleep(2.0)

    def test_1_drives_to_a_goal_through_the_mixer(self):
        state = self.loa.wait_for(lambda m: True, 10.0)
        self.assertEqual(state.level, LoaState.AUTONOMY)
        a = self.waypoints.poses[0].position
        self.client.send_goal(goal_at(a.x, a.y))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(150.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED,
                         self.client.get_goal_status_text())
        deciding = [m for _, m in self.diagnostics.messages
                    if m.state == ControllerDiagnostics.STATE_DECIDING]
        self.assertTrue(deciding, "the controller never evaluated its rules during the goal")
        self.assertEqual({m.rule_base for m in deciding}, {"mi"})  # no webcam: MI fallback
        self.assertTrue(any(s.status == GoalStatus.ACTIVE for _, m in self.expert_status.messages
                            for s in m.status_list))
        self.assertEqual(rospy.wait_for_message("collisions", UInt32, 5.0).data, 0)

    def test_2_stop_cancels_both_navigations(self):
        c = self.waypoints.poses[2].position
        self.client.send_goal(goal_at(c.x, c.y))
        rospy.sleep(3.0)
        rospy.Publisher("loa_request", LoaRequest, queue_size=1, latch=True).publish(
            LoaRequest(level=LoaState.STOP, initiator=LoaState.INITIATOR_OPERATOR))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(20.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        rospy.sleep(1.0)
        latest = self.expert_status.messages[-1][1].status_list
        self.assertFalse([s for s in latest if s.status == GoalStatus.ACTIVE],
                         "the expert kept its goal after stop")


if __name__ == "__main__":
    rostest.rosrun("caa_mi_tests", "test_trial", TrialTest)
