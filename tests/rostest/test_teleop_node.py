#!/usr/bin/env python3
"""rostest: joystick events become cmd_vel_teleop and LOA requests; no joystick, no
command; unplugging the joystick zeroes the velocity, then teleop goes quiet, and
replugging it brings it back."""
import os
import struct
import time
import unittest

import rospy
from caa_mi_msgs.msg import LoaRequest, LoaState
from geometry_msgs.msg import Twist

from ros_helpers import Recorder, run_suite

JS_EVENT_BUTTON, JS_EVENT_AXIS = 0x01, 0x02


def js_event(etype, number, value):
    return struct.pack("IhBB", 0, value, etype, number)


class FakeJoystick:
    """A FIFO at the device path, held open for writing like a plugged-in joystick."""

    def __init__(self, path):
        self.path = path
        self.fd = None

    def plug(self):
        if os.path.exists(self.path):
            os.unlink(self.path)
        os.mkfifo(self.path)
        self.fd = os.open(self.path, os.O_RDWR | os.O_NONBLOCK)

    def unplug(self):
        os.close(self.fd)
        self.fd = None
        os.unlink(self.path)

    def send(self, *events):
        os.write(self.fd, b"".join(events))


class TeleopTest(unittest.TestCase):
    """Each test starts with the joystick unplugged and teleop quiet (setUp)."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_teleop")
        cls.cmd = Recorder("cmd_vel_teleop", Twist)
        cls.requests = Recorder("loa_request", LoaRequest)
        cls.device = FakeJoystick(rospy.get_param("~dev"))
        deadline = time.monotonic() + 30.0
        while cls.cmd.sub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.1)  # until teleop's publisher is connected: it is up
        assert cls.cmd.sub.get_num_connections() > 0, "teleop never came up"

    @classmethod
    def tearDownClass(cls):
        if cls.device.fd is not None:
            cls.device.unplug()

    def setUp(self):
        if self.device.fd is not None:
            self.device.unplug()
        self.assertTrue(self.cmd.wait_quiet(1.0, 10.0),
                        "teleop kept publishing with the joystick unplugged")

    def drive_full_forward(self, since):
        """Plug the joystick in and push the stick fully forward; asserts 0.5 m/s follows."""
        self.device.plug()
        self.device.send(js_event(JS_EVENT_AXIS, 0, 0), js_event(JS_EVENT_AXIS, 1, -32767))
        msg = self.cmd.wait_for(lambda m: abs(m.linear.x - 0.5) < 1e-6, 10.0, since=since)
        self.assertIsNotNone(msg, "full forward stick did not give 0.5 m/s")

    def test_no_joystick_publishes_nothing(self):
        # Quiet, so that a second teleop source on the topic is not overwritten by zeros.
        start = time.monotonic()
        time.sleep(2.0)  # the stretch watched
        self.assertEqual(self.cmd.since(start), [], "teleop publishes without a joystick")

    def test_stick_drives(self):
        self.drive_full_forward(time.monotonic())
        # A stick held still keeps driving: the driver repeats Joy while nothing changes.
        time.sleep(1.5)  # the stretch watched, the stick untouched
        recent = self.cmd.since(time.monotonic() - 0.5)
        self.assertTrue(recent and all(abs(m.linear.x - 0.5) < 1e-6 for _, m in recent))

    def test_button_requests_autonomy(self):
        self.device.plug()
        start = time.monotonic()
        self.device.send(js_event(JS_EVENT_BUTTON, 0, 1))
        request = self.requests.wait_for(lambda m: True, 5.0, since=start)
        self.assertIsNotNone(request)
        self.assertEqual((request.level, request.initiator),
                         (LoaState.AUTONOMY, LoaState.INITIATOR_OPERATOR))
        self.device.send(js_event(JS_EVENT_BUTTON, 0, 0))

    def test_unplug_stops_and_replug_resumes(self):
        self.drive_full_forward(time.monotonic())
        self.device.unplug()
        unplugged = time.monotonic()
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.0, 5.0,
                                               since=unplugged),
                             "the velocity did not drop to zero when the joystick went away")
        time.sleep(1.5)  # a few zeros, then quiet until the joystick speaks again
        quiet = self.cmd.since(time.monotonic() - 1.0)
        self.assertEqual(quiet, [], "teleop keeps publishing after the joystick went away")
        self.drive_full_forward(time.monotonic())


if __name__ == "__main__":
    run_suite("test_teleop", TeleopTest)
