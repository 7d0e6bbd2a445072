#!/usr/bin/env python3
"""rostest: the mixer forwards the active source, zeroes silent ones and publishes the LOA."""
import math
import time
import unittest

import rospy
from actionlib_msgs.msg import GoalID
from caa_mi_msgs.msg import LoaState
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool

from ros_helpers import LoaClient, Recorder, Repeater, run_suite, twist, wait_for_subscribers

TIMEOUT = 0.5  # config/mixer.yaml


def is_zero(msg):
    return msg.linear.x == 0.0 and msg.angular.z == 0.0


class MixerTest(unittest.TestCase):
    """Each test starts in teleop with the e-stop released and no source sending (setUp),
    and counts switches from the state it started in."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_mixer")
        cls.cmd = Recorder("cmd_vel", Twist)
        cls.loa = LoaClient()
        cls.cancel = Recorder("move_base/cancel", GoalID)
        cls.pub_teleop = rospy.Publisher("cmd_vel_teleop", Twist, queue_size=10)
        cls.pub_nav = rospy.Publisher("cmd_vel_nav", Twist, queue_size=10)
        cls.e_stop = rospy.Publisher("e_stop", Bool, queue_size=1, latch=True)
        assert wait_for_subscribers([cls.pub_teleop, cls.pub_nav, cls.loa.publisher,
                                     cls.e_stop])
        cls.first_state = cls.loa.current()

    def setUp(self):
        self.e_stop.publish(Bool(False))
        self.loa.request(LoaState.TELEOP)

    def repeater(self, publisher, msg):
        """A source sending ``msg`` at 20 Hz until the test ends."""
        repeater = Repeater(publisher, 20.0)
        repeater.msg = msg
        self.addCleanup(repeater.stop)
        return repeater

    def test_starts_in_teleop_latched(self):
        self.assertEqual(self.first_state.level, LoaState.TELEOP)
        self.assertEqual(self.first_state.initiator, LoaState.INITIATOR_SYSTEM)

    def test_forwards_teleop_and_zeroes_it_when_silent(self):
        start = time.monotonic()
        repeater = self.repeater(self.pub_teleop, twist(0.3))
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.3, 5.0, since=start))
        time.sleep(0.5)  # a stretch of commands forwarded
        silent_since = repeater.stop()
        zero = self.cmd.wait_for(is_zero, 3.0, since=silent_since + TIMEOUT)
        self.assertIsNotNone(zero, "no zero velocity after the teleop source fell silent")
        time.sleep(1.0)  # the stretch watched for a replayed command
        late = [m for t, m in self.cmd.since(silent_since + TIMEOUT + 0.2) if not is_zero(m)]
        self.assertEqual(late, [], "the silent source's last command was replayed")
        # Never zero-free for long: the watchdog keeps sending zero while the source is silent.
        self.assertGreater(len(self.cmd.since(silent_since + TIMEOUT + 0.2)), 3)

    def test_nan_command_gives_zero(self):
        start = time.monotonic()
        self.pub_teleop.publish(twist(math.nan))
        time.sleep(0.5)  # the stretch watched
        after = self.cmd.since(start)
        self.assertTrue(after, "the mixer published nothing after a NaN command")
        self.assertTrue(all(is_zero(m) for _, m in after))

    def test_autonomy_forwards_navigation_only(self):
        start = time.monotonic()
        before = self.loa.current()
        state = self.loa.request(LoaState.AUTONOMY)
        self.assertEqual(state.initiator, LoaState.INITIATOR_OPERATOR)
        self.assertEqual(state.operator_switches, before.operator_switches + 1)
        self.assertEqual(state.previous_level, LoaState.TELEOP)
        self.assertIsNotNone(self.cmd.wait_for(is_zero, 2.0, since=start),
                             "no zero twist on the level change")
        self.repeater(self.pub_teleop, twist(0.4))
        self.repeater(self.pub_nav, twist(0.2))
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.2, 5.0, since=start))
        time.sleep(0.5)  # the stretch watched for the teleop source
        self.assertFalse([m for _, m in self.cmd.since(start) if m.linear.x == 0.4],
                         "the inactive teleop source reached the base")

    def test_stop_cancels_goals_and_sends_zero(self):
        autonomy = self.loa.request(LoaState.AUTONOMY)
        start = time.monotonic()
        self.repeater(self.pub_nav, twist(0.25))
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.25, 5.0, since=start))
        state = self.loa.request(LoaState.STOP)
        stopped = time.monotonic()
        self.assertEqual(state.operator_switches, autonomy.operator_switches + 1)
        self.assertIsNotNone(self.cancel.wait_for(lambda m: m.id == "", 5.0, since=start),
                             "stop did not cancel the navigation goals")
        time.sleep(1.0)  # the stretch watched, navigation still sending
        after = self.cmd.since(stopped + 0.1)
        self.assertTrue(after and all(is_zero(m) for _, m in after))

    def test_teleop_to_autonomy_does_not_cancel(self):
        start = time.monotonic()
        self.loa.request(LoaState.AUTONOMY)
        time.sleep(0.5)  # the stretch watched for a cancel
        self.assertEqual(self.cancel.since(start), [])

    def test_e_stop_forces_zero_until_released(self):
        start = time.monotonic()
        self.repeater(self.pub_teleop, twist(0.3))
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.3, 5.0, since=start))
        self.e_stop.publish(Bool(True))
        engaged = time.monotonic()
        self.assertIsNotNone(self.cmd.wait_for(is_zero, 3.0, since=engaged))
        time.sleep(1.0)  # the stretch watched, teleop still sending
        late = self.cmd.since(engaged + 0.3)
        self.assertTrue(late and all(is_zero(m) for _, m in late),
                        "commands went through an engaged e-stop")
        self.e_stop.publish(Bool(False))
        released = time.monotonic()
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.3, 5.0,
                                               since=released))


if __name__ == "__main__":
    run_suite("test_mixer", MixerTest)
