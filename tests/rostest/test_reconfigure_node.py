#!/usr/bin/env python3
"""rostest: effective parameters on the server, and dynamic_reconfigure of the mixer's
timeouts, the availability thresholds, the controller's enable and the laser noise."""
import dataclasses
import math
import time
import unittest

import rospy
from caa_mi_msgs.msg import Availability, ControllerDiagnostics, HeadPose
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import Twist
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Empty

from caa_mi.availability import AvailabilityParameters
from caa_mi.controller import ControllerParameters
from caa_mi.mixer import MixerParameters
from caa_mi.signals import SamplerTimeouts
from caa_mi_sim.laser_noise import LaserNoiseParameters
from ros_helpers import Recorder, Repeater, run_suite, twist, wait_for_subscribers

# Every node's parameters with their defaults: the dataclasses', and the node's own.
EFFECTIVE = {
    "mixer": ([MixerParameters], {"cancel_topics": ["move_base/cancel"]}),
    "availability": ([AvailabilityParameters], {"attention_calibration": ""}),
    "mi_controller": ([ControllerParameters, SamplerTimeouts],
                      {"rule_base": "caa_mi", "fallback_rule_base": "mi",
                       "attention_calibration": ""}),
    "laser_noise": ([LaserNoiseParameters], {}),
}


def client(node):
    return Client(node, timeout=30)


class ReconfigureTest(unittest.TestCase):
    """Every node runs with its defaults when a test starts: each change a test makes through
    :meth:`reconfigure` is undone when it ends, passed or failed."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_reconfigure")
        cls.cmd = Recorder("cmd_vel", Twist)
        cls.availability = Recorder("availability", Availability)
        cls.diagnostics = Recorder("mi_controller/diagnostics", ControllerDiagnostics)
        cls.noisy = Recorder("scan_with_noise", LaserScan)
        cls.noise_active = Recorder("laser_noise/active", Bool)
        cls.pub_teleop = rospy.Publisher("cmd_vel_teleop", Twist, queue_size=10)
        cls.pub_pose = rospy.Publisher("head_pose", HeadPose, queue_size=10)
        cls.pub_scan = rospy.Publisher("scan", LaserScan, queue_size=10)
        cls.pub_trigger = rospy.Publisher("laser_noise/trigger", Empty, queue_size=1)
        assert wait_for_subscribers([cls.pub_teleop, cls.pub_pose, cls.pub_scan,
                                     cls.pub_trigger])

    def reconfigure(self, node, **changes):
        """Change ``node``'s parameters, and put back the values they had when the test
        ends; returns the configuration the node took."""
        before = client(node).get_configuration(timeout=30)
        self.addCleanup(client(node).update_configuration,
                        {name: before[name] for name in changes})
        return client(node).update_configuration(changes)

    def test_every_node_puts_its_effective_parameters_on_the_server(self):
        for node, (classes, extras) in EFFECTIVE.items():
            client(node)  # the node is up and has served its parameters
            expected = dict(extras)
            for cls in classes:
                expected.update({f.name: f.default for f in dataclasses.fields(cls)})
            for name, value in expected.items():
                self.assertTrue(rospy.has_param("/%s/%s" % (node, name)),
                                "/%s/%s is not on the parameter server" % (node, name))
                self.assertEqual(rospy.get_param("/%s/%s" % (node, name)), value,
                                 "/%s/%s" % (node, name))

    def test_mixer_timeout_reconfigured(self):
        config = self.reconfigure("mixer", teleop_timeout=3.0)
        self.assertEqual(config["teleop_timeout"], 3.0)
        self.assertEqual(rospy.get_param("/mixer/teleop_timeout"), 3.0)
        sent = time.monotonic()
        self.pub_teleop.publish(twist(0.3))
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.3, 5.0, since=sent))
        time.sleep(1.5)  # the stretch watched
        zeros = [m for t, m in self.cmd.since(sent) if m.linear.x == 0.0]
        self.assertEqual(zeros, [], "zero within 1.5 s of a command under a 3 s timeout")
        self.reconfigure("mixer", teleop_timeout=0.5)
        self.assertIsNotNone(self.cmd.wait_for(lambda m: m.linear.x == 0.0, 3.0,
                                               since=time.monotonic()),
                             "no zero once the timeout was 0.5 s again")

    def test_availability_thresholds_reconfigured(self):
        start = time.monotonic()
        repeater = Repeater(self.pub_pose, 30.0)
        repeater.msg = HeadPose(face_found=True, yaw=21.0, confidence=1.0)
        self.addCleanup(repeater.stop)
        self.assertIsNotNone(self.availability.wait_for(
            lambda m: m.state == Availability.UNAVAILABLE, 10.0, since=start),
            "21 deg is past the default 18 / 22 deg crossover")
        refused = self.reconfigure("availability", available_max=30.0, unavailable_min=25.0)
        self.assertEqual((refused["available_max"], refused["unavailable_min"]),
                         (18.0, 22.0), "available_max > unavailable_min was taken")
        self.reconfigure("availability", available_max=24.0, unavailable_min=28.0)
        self.assertIsNotNone(self.availability.wait_for(
            lambda m: m.state == Availability.AVAILABLE, 5.0, since=time.monotonic()))

    def test_controller_disabled_and_enabled(self):
        self.reconfigure("mi_controller", enabled=False)
        self.assertIsNotNone(self.diagnostics.wait_for(
            lambda m: m.state == ControllerDiagnostics.STATE_DISABLED, 5.0,
            since=time.monotonic()))
        self.reconfigure("mi_controller", enabled=True)
        self.assertIsNotNone(self.diagnostics.wait_for(
            lambda m: m.state != ControllerDiagnostics.STATE_DISABLED, 5.0,
            since=time.monotonic()))

    def test_laser_noise_sigma_reconfigured(self):
        scan = LaserScan(range_min=0.1, range_max=30.0, ranges=[5.0] * 50)
        self.reconfigure("laser_noise", sigma_fraction=0.0)
        triggered = time.monotonic()
        self.pub_trigger.publish(Empty())
        self.assertIsNotNone(self.noise_active.wait_for(lambda m: m.data, 5.0, since=triggered),
                             "the trigger did not start the noise")

        def passed_through():
            since = time.monotonic()
            self.pub_scan.publish(scan)
            msg = self.noisy.wait_for(lambda m: True, 5.0, since=since)
            self.assertIsNotNone(msg)
            return list(msg.ranges)

        self.assertEqual(passed_through(), [5.0] * 50, "noise with sigma_fraction 0")
        self.reconfigure("laser_noise", sigma_fraction=0.3)
        noisy = passed_through()
        self.assertTrue(any(not math.isclose(r, 5.0) for r in noisy), "no noise at sigma 0.3")


if __name__ == "__main__":
    run_suite("test_reconfigure", ReconfigureTest)
