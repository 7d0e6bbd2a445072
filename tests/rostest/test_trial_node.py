#!/usr/bin/env python3
"""rostest: sim + navigation + mixer + controller, wired as in a trial: a goal clicked in
autonomy is driven to through the mixer, the expert shadows it, the controller evaluates
(the MI rules, with no webcam), and stop cancels the goal on both navigations.

Each test starts from autonomy (:meth:`TrialTest.setUp` requests it and waits for it), so
none depends on another having run before it."""
import time
import unittest

import rospy
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from caa_mi_msgs.msg import ControllerDiagnostics, LoaState
from std_msgs.msg import UInt32

from ros_helpers import (LoaClient, Recorder, goal_at, navigation_client, run_suite,
                         wait_for_subscribers)


def _active(status_array):
    return [s for s in status_array.status_list if s.status == GoalStatus.ACTIVE]


class TrialTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_trial")
        cls.diagnostics = Recorder("mi_controller/diagnostics", ControllerDiagnostics)
        cls.expert_status = Recorder("expert_move_base/status", GoalStatusArray)
        cls.loa = LoaClient()
        cls.client, cls.waypoints = navigation_client()
        assert wait_for_subscribers([cls.loa.publisher]), "nothing subscribes to loa_request"
        # The controller ticks (it publishes its diagnostics every tick once it is up).
        assert cls.diagnostics.wait_for(lambda m: True, 60.0), "mi_controller never ticked"

    def setUp(self):
        self.loa.request(LoaState.AUTONOMY)

    def test_the_trial_starts_in_the_launchs_initial_level(self):
        first = self.loa.states.wait_for(lambda m: True, 10.0)
        self.assertEqual(first.level, LoaState.AUTONOMY)  # trial.test: initial_level autonomy

    def test_drives_to_a_goal_through_the_mixer(self):
        start = time.monotonic()
        a = self.waypoints.poses[0].position
        self.client.send_goal(goal_at(a.x, a.y))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(150.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED,
                         self.client.get_goal_status_text())
        deciding = [m for _, m in self.diagnostics.since(start)
                    if m.state == ControllerDiagnostics.STATE_DECIDING]
        self.assertTrue(deciding, "the controller never evaluated its rules during the goal")
        self.assertEqual({m.rule_base for m in deciding}, {"mi"})  # no webcam: MI fallback
        self.assertTrue(any(_active(m) for _, m in self.expert_status.since(start)))
        self.assertEqual(rospy.wait_for_message("collisions", UInt32, 5.0).data, 0)

    def test_stop_cancels_both_navigations(self):
        sent = time.monotonic()
        c = self.waypoints.poses[2].position
        self.client.send_goal(goal_at(c.x, c.y))
        # Both navigations have taken the goal before the stop.
        self.assertIsNotNone(self.expert_status.wait_for(_active, 20.0, since=sent),
                             "the expert never took the goal")
        deadline = time.monotonic() + 20.0
        while self.client.get_state() != GoalStatus.ACTIVE and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertEqual(self.client.get_state(), GoalStatus.ACTIVE)
        stopped = time.monotonic()
        self.loa.request(LoaState.STOP)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(20.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        self.assertIsNotNone(
            self.expert_status.wait_for(lambda m: not _active(m), 10.0, since=stopped),
            "the expert kept its goal after stop")


if __name__ == "__main__":
    run_suite("test_trial", TrialTest)
