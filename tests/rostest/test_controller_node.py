#!/usr/bin/env python3
"""rostest: CAA-MI hands a teleoperated robot to autonomy when the operator looks away,
keeps an autonomous robot in autonomy while the operator is away, and falls back to the MI
rules when availability goes silent."""
import time
import unittest

import rospy
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from caa_mi_msgs.msg import Availability, ControllerDiagnostics, LoaState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist

from ros_helpers import LoaClient, Recorder, Repeater, run_suite, twist, wait_for_subscribers

AWAY = Availability(state=Availability.UNAVAILABLE, yaw=-35.0, cognitive_availability=35.0)
LOOKING = Availability(state=Availability.AVAILABLE, yaw=2.0, cognitive_availability=2.0)
WARMUP_S = 16 / 5.0


class ControllerTest(unittest.TestCase):
    """The expert drives a goal at 0.3 m/s throughout; the operator's commands match it, and
    the robot's own navigation is stuck. Each test puts the operator and the level where it
    starts (:meth:`start_in`)."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_controller")
        cls.loa = LoaClient()
        cls.diag = Recorder("mi_controller/diagnostics", ControllerDiagnostics)
        cls.lab_diagnostics = Recorder("/diagnostics", DiagnosticArray)
        pubs = {name: rospy.Publisher(name, msg_type, queue_size=10) for name, msg_type in (
            ("expert_move_base/status", GoalStatusArray), ("cmd_vel_expert", Twist),
            ("cmd_vel_teleop", Twist), ("cmd_vel_nav", Twist), ("availability", Availability))}
        assert wait_for_subscribers(list(pubs.values()) + [cls.loa.publisher])
        cls.status = Repeater(pubs["expert_move_base/status"], 5.0)
        cls.expert = Repeater(pubs["cmd_vel_expert"], 10.0)
        cls.teleop = Repeater(pubs["cmd_vel_teleop"], 10.0)
        cls.nav = Repeater(pubs["cmd_vel_nav"], 10.0)
        cls.availability = Repeater(pubs["availability"], 10.0)
        cls.status.msg = GoalStatusArray(status_list=[GoalStatus(status=GoalStatus.ACTIVE)])
        cls.expert.msg = twist(0.3)
        cls.teleop.msg = twist(0.3)
        cls.nav.msg = twist(0.0)

    def start_in(self, level, availability):
        """The operator's ``availability`` (a message, or None for a silent camera), then
        ``level`` as the operator's choice; returns the LoaState in force."""
        self.availability.msg = availability
        return self.loa.request(level)

    def test_looking_away_switches_teleop_to_autonomy(self):
        before = self.start_in(LoaState.TELEOP, LOOKING)
        start = time.monotonic()
        self.availability.msg = AWAY
        state = self.loa.states.wait_for(lambda m: m.level == LoaState.AUTONOMY,
                                         WARMUP_S + 10.0, since=start)
        self.assertIsNotNone(state, "the controller did not hand control to autonomy")
        self.assertEqual(state.initiator, LoaState.INITIATOR_AI)
        self.assertEqual(state.ai_switches, before.ai_switches + 1)
        fired = self.diag.wait_for(lambda m: m.switch_requested, 1.0, since=start)
        self.assertEqual((fired.rule_base, fired.rule), ("caa_mi", 1))
        self.assertLess(fired.error, 0.05)  # it was not the error: the operator looked away

    def test_operator_away_keeps_autonomy_despite_a_large_error(self):
        self.start_in(LoaState.AUTONOMY, AWAY)
        start = time.monotonic()
        # The autonomous robot is stuck (error 0.1, very large) while the operator is away.
        deciding = self.diag.wait_for(
            lambda m: m.state == ControllerDiagnostics.STATE_DECIDING and m.current_loa == 2
            and m.error_average > 0.09, 30.0, since=start)
        self.assertIsNotNone(deciding, "the controller never evaluated the autonomy case")
        watched = time.monotonic()
        time.sleep(3.0)  # the stretch watched for a switch
        ticks = [m for _, m in self.diag.since(watched)
                 if m.state == ControllerDiagnostics.STATE_DECIDING]
        self.assertGreater(len(ticks), 10)
        self.assertEqual({m.rule for m in ticks if m.error_average > 0.09}, {2})
        self.assertFalse(any(m.switch_requested for m in ticks))
        self.assertFalse([m for _, m in self.loa.states.since(start)
                          if m.level != LoaState.AUTONOMY])

    def test_silent_availability_falls_back_to_mi(self):
        self.start_in(LoaState.AUTONOMY, AWAY)
        start = time.monotonic()
        self.availability.msg = None
        state = self.loa.states.wait_for(lambda m: m.level == LoaState.TELEOP, 15.0,
                                         since=start)
        self.assertIsNotNone(state, "MI did not hand the stuck robot back to the operator")
        self.assertEqual(state.initiator, LoaState.INITIATOR_AI)
        fired = self.diag.wait_for(lambda m: m.switch_requested, 1.0, since=start)
        self.assertEqual(fired.rule_base, "mi")
        self.assertFalse(fired.availability_known)
        # The lab's tools see it too: a WARN on /diagnostics naming the cause.
        report = self.lab_diagnostics.wait_for(
            lambda m: any(s.name == "caa_mi: controller" and s.level == DiagnosticStatus.WARN
                          and "availability unknown" in s.message for s in m.status),
            5.0, since=start)
        self.assertIsNotNone(report, "no WARN from the controller on /diagnostics")


if __name__ == "__main__":
    run_suite("test_controller", ControllerTest)
