#!/usr/bin/env python3
"""rostest: the mixer forwards the active source, zeroes silent ones and publishes the LOA."""
import math
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalID
from caa_mi_msgs.msg import LoaRequest, LoaState
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool

from ros_helpers import Recorder, Repeater, twist, wait_for_subscribers

TIMEOUT = 0.5  # config/mixer.yaml


def is_zero(msg):
    return msg.linear.x == 0.0 and msg.angular.z == 0.0


class MixerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_mixer")
        cls.cmd = Recorder("cmd_vel", Twist)
        cls.state = Recorder("loa_state", LoaState)
        cls.cancel = Recorder("move_base/cancel", GoalID)
        cls.pub_teleop = rospy.Publisher("cmd_vel_teleop", Twist, queue_size=10)
        cls.pub_nav = rospy.Publisher("cmd_vel_nav", Twist, queue_size=10)
        cls.pub_request = rospy.Publisher("loa_request", LoaRequest, queue_size=10)
        assert wait_for_subscribers([cls.pub_teleop, cls.pub_nav, cls.pub_request])
        assert cls.state.wait_for(lambda m: True, 10.0) is not None

    def request(self, level):
        self.pub_request.publish(LoaRequest(level=level, initiator=LoaState.INITIATOR_OPERATOR,
                                            reason="test"))
        state = self.state.wait_for(lambda m: m.level == level, 5.0)
        self.assertIsNotNone(state, "the mixer did not switch to level %d" % level)
        return state

    def test_1_starts_in_teleop_latched(self):
        first = self.state.messages[0][1]
        self.assertEqual(first.level, LoaState.TELEOP)
        self.assertEqual(first.initiator, LoaState.INITIATOR_SYSTEM)

    def test_2_forwards_teleop_and_zeroes_it_when_silent(self):
        repeater = Repeater(self.pub_teleop, 20.0)
        repeater.msg = twist(0.3)
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.3, 5.0))
        time.sleep(0.5)
        repeater.msg = None
        time.sleep(0.1)
        silent_since = repeater.last_sent
        zero = self.cmd.wait_for(is_zero, 3.0, since=silent_since + TIMEOUT)
        self.assertIsNotNone(zero, "no zero velocity after the teleop source fell silent")
        time.sleep(1.0)
        late = [m for t, m in self.cmd.since(silent_since + TIMEOUT + 0.2) if not is_zero(m)]
        self.assertEqual(late, [], "the silent source's last command was replayed")
        # Never zero-free for long: the watchdog keeps sending zero while the source is silent.
        self.assertGreater(len(self.cmd.since(silent_since + TIMEOUT + 0.2)), 3)

    def test_3_nan_command_gives_zero(self):
        start = time.monotonic()
        self.pub_teleop.publish(twist(math.nan))
        time.sleep(0.5)
        after = self.cmd.since(start)
        self.assertTrue(after, "the mixer published nothing after a NaN command")
        self.assertTrue(all(is_zero(m) for _, m in after))

    def test_4_autonomy_forwards_navigation_only(self):
        start = time.monotonic()
        state = self.request(LoaState.AUTONOMY)
        self.assertEqual(state.initiator, LoaState.INITIATOR_OPERATOR)
        self.assertEqual(state.operator_switches, 1)
        self.assertEqual(state.previous_level, LoaState.TELEOP)
        self.assertIsNotNone(self.cmd.wait_for(is_zero, 2.0, since=start),
                             "no zero twist on the level change")
        teleop, nav = Repeater(self.pub_teleop, 20.0), Repeater(self.pub_nav, 20.0)
        teleop.msg, nav.msg = twist(0.4), twist(0.2)
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.2, 5.0, since=start))
        time.sleep(0.5)
        teleop.msg = nav.msg = None
        self.assertFalse([m for _, m in self.cmd.since(start) if m.linear.x == 0.4],
                         "the inactive teleop source reached the base")

    def test_5_stop_cancels_goals_and_sends_zero(self):
        start = time.monotonic()
        nav = Repeater(self.pub_nav, 20.0)
        nav.msg = twist(0.25)
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.25, 5.0, since=start))
        state = self.request(LoaState.STOP)
        stopped = time.monotonic()
        self.assertEqual(state.operator_switches, 2)
        self.assertIsNotNone(self.cancel.wait_for(lambda m: m.id == "", 5.0),
                             "stop did not cancel the navigation goals")
        time.sleep(1.0)
        nav.msg = None
        after = self.cmd.since(stopped + 0.1)
        self.assertTrue(after and all(is_zero(m) for _, m in after))

    def test_6_teleop_to_autonomy_does_not_cancel(self):
        self.request(LoaState.TELEOP)
        cancels = len(self.cancel.messages)
        self.request(LoaState.AUTONOMY)
        time.sleep(0.5)
        self.assertEqual(len(self.cancel.messages), cancels)

    def test_7_e_stop_forces_zero_until_released(self):
        self.request(LoaState.TELEOP)
        lock = rospy.Publisher("e_stop", Bool, queue_size=1, latch=True)
        repeater = Repeater(self.pub_teleop, 20.0)
        repeater.msg = twist(0.3)
        try:
            self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.3, 5.0))
            lock.publish(Bool(True))
            engaged = time.monotonic()
            self.assertIsNotNone(self.cmd.wait_for(is_zero, 3.0, since=engaged))
            time.sleep(1.0)
            late = self.cmd.since(engaged + 0.3)
            self.assertTrue(late and all(is_zero(m) for _, m in late),
                            "commands went through an engaged e-stop")
            lock.publish(Bool(False))
            released = time.monotonic()
            self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.3, 5.0,
                                                   since=released))
        finally:
            repeater.msg = None


if __name__ == "__main__":
    rostest.rosrun("caa_mi_tests", "test_mixer", MixerTest)
