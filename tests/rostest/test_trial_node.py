#!/usr/bin/env python3
"""rostest: sim + navigation + mixer + controller, wired as in a trial: a goal clicked in
autonomy is driven to through the mixer, the expert shadows it, the controller evaluates
(the MI rules, with no webcam), and stop cancels the goal on both navigations."""
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from caa_mi_msgs.msg import ControllerDiagnostics, LoaRequest, LoaState
from std_msgs.msg import UInt32

from ros_helpers import Recorder, goal_at, navigation_client


def _has_active_goal(status_array):
    return any(s.status == GoalStatus.ACTIVE for s in status_array.status_list)


class TrialTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_trial")
        cls.diagnostics = Recorder("mi_controller/diagnostics", ControllerDiagnostics)
        cls.expert_status = Recorder("expert_move_base/status", GoalStatusArray)
        cls.loa = Recorder("loa_state", LoaState)
        cls.request = rospy.Publisher("loa_request", LoaRequest, queue_size=1, latch=True)
        cls.client, cls.waypoints = navigation_client()
        assert cls.loa.wait_for(lambda m: True, 10.0) is not None, "no loa_state"
        assert cls.expert_status.wait_for(lambda m: True, 10.0) is not None, "no expert status"

    def in_autonomy(self):
        """Each test starts in autonomy, whatever ran before it (the launch starts there)."""
        if self.loa.messages[-1][1].level != LoaState.AUTONOMY:
            self.request.publish(LoaRequest(level=LoaState.AUTONOMY,
                                            initiator=LoaState.INITIATOR_OPERATOR))
        since = self.loa.messages[-1][0]
        state = self.loa.wait_for(lambda m: m.level == LoaState.AUTONOMY, 10.0, since=since)
        self.assertIsNotNone(state, "the mixer did not switch to autonomy")

    def test_drives_to_a_goal_through_the_mixer(self):
        self.in_autonomy()
        a = self.waypoints.poses[0].position
        self.client.send_goal(goal_at(a.x, a.y))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(150.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED,
                         self.client.get_goal_status_text())
        deciding = [m for _, m in self.diagnostics.messages
                    if m.state == ControllerDiagnostics.STATE_DECIDING]
        self.assertTrue(deciding, "the controller never evaluated its rules during the goal")
        self.assertEqual({m.rule_base for m in deciding}, {"mi"})  # no webcam: MI fallback
        self.assertTrue(any(_has_active_goal(m) for _, m in self.expert_status.messages))
        self.assertEqual(rospy.wait_for_message("collisions", UInt32, 5.0).data, 0)

    def test_stop_cancels_both_navigations(self):
        self.in_autonomy()
        c = self.waypoints.poses[2].position
        self.client.send_goal(goal_at(c.x, c.y))
        self.assertIsNotNone(self.expert_status.wait_for(_has_active_goal, 20.0),
                             "the expert never took the goal")
        deadline = time.monotonic() + 20.0
        while self.client.get_state() != GoalStatus.ACTIVE and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertEqual(self.client.get_state(), GoalStatus.ACTIVE,
                         "the robot's move_base never took the goal")
        self.request.publish(LoaRequest(level=LoaState.STOP,
                                        initiator=LoaState.INITIATOR_OPERATOR))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(20.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        stopped = time.monotonic()
        self.assertIsNotNone(self.expert_status.wait_for(lambda m: not _has_active_goal(m),
                                                         5.0, since=stopped),
                             "the expert kept its goal after stop")


if __name__ == "__main__":
    rostest.rosrun("caa_mi_tests", "test_trial", TrialTest)
