#!/usr/bin/env python3
"""rostest: the simulation bridge publishes what a real robot would, in sim time, and its
services pause it, move the robot and reset the world."""
import math
import time
import unittest

import rospy
import tf2_ros
from caa_mi_msgs.srv import SetRobotPose
from geometry_msgs.msg import Pose2D, PoseArray, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, LaserScan
from std_msgs.msg import UInt32
from std_srvs.srv import Empty, SetBool

from ros_helpers import Recorder, run_suite

RATES = {"scan": 20.0, "odom": 50.0, "ground_truth": 50.0, "camera/image_raw": 10.0,
         "camera/camera_info": 10.0}
START = (-8.0, -9.0)  # the arena's start pose, where the world's reset puts the robot
TYPES = {"scan": LaserScan, "odom": Odometry, "ground_truth": Odometry,
         "camera/image_raw": Image, "camera/camera_info": CameraInfo}


class SimTest(unittest.TestCase):
    """Each test starts with the simulation running and the robot at rest at its start pose
    (setUp resumes it and resets the world)."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim")
        cls.recorders = {topic: Recorder(topic, TYPES[topic]) for topic in RATES}
        cls.clock = Recorder("/clock", Clock)
        cls.buffer = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        for topic, recorder in cls.recorders.items():
            assert recorder.wait_for(lambda m: True, 30.0) is not None, topic
        for service in ("sim_bridge/pause", "sim_bridge/reset", "sim_bridge/set_pose"):
            rospy.wait_for_service(service, 30.0)
        cls.pause = rospy.ServiceProxy("sim_bridge/pause", SetBool)
        cls.reset = rospy.ServiceProxy("sim_bridge/reset", Empty)
        cls.set_pose = rospy.ServiceProxy("sim_bridge/set_pose", SetRobotPose)

    def setUp(self):
        self.pause(False)
        since = time.monotonic()
        self.reset()
        self.at_start = self.truth_at(START, since)

    def truth_at(self, xy, since):
        """The first ground truth after ``since`` with the robot at ``xy`` (1 cm)."""
        got = self.recorders["ground_truth"].wait_for(
            lambda m: math.dist((m.pose.pose.position.x, m.pose.pose.position.y), xy) < 0.01,
            10.0, since=since)
        self.assertIsNotNone(got, "the ground truth never showed the robot at %s" % (xy,))
        return got

    def latest(self, topic):
        return self.recorders[topic].messages[-1][1]

    def test_clock_advances_and_use_sim_time(self):
        self.assertTrue(rospy.get_param("/use_sim_time"))
        start = time.monotonic()
        first = self.clock.wait_for(lambda m: True, 5.0, since=start).clock
        self.assertIsNotNone(self.clock.wait_for(lambda m: m.clock > first, 5.0, since=start),
                             "the clock did not advance")
        stamps = [m.clock.to_sec() for _, m in self.clock.messages]
        self.assertEqual(stamps, sorted(stamps))

    def test_frames(self):
        scan = self.latest("scan")
        self.assertEqual(scan.header.frame_id, "laser")
        self.assertEqual(len(scan.ranges), 541)
        self.assertAlmostEqual(scan.angle_max - scan.angle_min, math.radians(270), places=5)
        odom = self.latest("odom")
        self.assertEqual((odom.header.frame_id, odom.child_frame_id), ("odom", "base_link"))
        truth = self.latest("ground_truth")
        self.assertEqual((truth.header.frame_id, truth.child_frame_id), ("map", "base_link"))
        image = self.latest("camera/image_raw")
        self.assertEqual((image.encoding, image.width, image.height), ("rgb8", 320, 240))
        self.assertEqual(image.header.frame_id, "camera_optical_frame")
        for _, msg in self.recorders["scan"].messages:  # stamped in sim time, not wall time
            self.assertLess(msg.header.stamp.to_sec(), 1e6)

    def test_tf_tree(self):
        for parent, child in (("map", "odom"), ("odom", "base_link"), ("map", "base_link"),
                              ("base_link", "laser"), ("base_link", "camera_optical_frame")):
            self.assertTrue(self.buffer.can_transform(parent, child, rospy.Time(0),
                                                      rospy.Duration(5.0)),
                            "no transform %s -> %s" % (parent, child))
        laser = self.buffer.lookup_transform("base_link", "laser", rospy.Time(0))
        self.assertAlmostEqual(laser.transform.translation.x, 0.35)
        robot = self.buffer.lookup_transform("map", "base_link", self.at_start.header.stamp,
                                             rospy.Duration(5.0))
        self.assertAlmostEqual(robot.transform.translation.x, START[0], places=2)
        self.assertAlmostEqual(robot.transform.translation.y, START[1], places=2)

    def test_rates_in_sim_time(self):
        start = rospy.get_time()
        rospy.sleep(5.0)  # the stretch counted, in sim time
        end = rospy.get_time()
        for topic, rate in RATES.items():
            stamps = [m.header.stamp.to_sec() for _, m in self.recorders[topic].messages]
            inside = [s for s in stamps if start + 0.5 <= s < end - 0.5]
            measured = len(inside) / (end - start - 1.0)
            self.assertAlmostEqual(measured, rate, delta=0.1 * rate,
                                   msg="%s at %.1f Hz in sim time" % (topic, measured))

    def test_maps_and_waypoints_are_latched(self):
        static = rospy.wait_for_message("map", OccupancyGrid, 10.0)
        truth = rospy.wait_for_message("map_ground_truth", OccupancyGrid, 10.0)
        self.assertEqual((static.info.width, static.info.height), (480, 480))
        self.assertGreater(sum(v == 100 for v in truth.data), sum(v == 100 for v in static.data))
        waypoints = rospy.wait_for_message("waypoints", PoseArray, 10.0)
        self.assertEqual(len(waypoints.poses), 6)
        self.assertEqual(rospy.wait_for_message("collisions", UInt32, 10.0).data, 0)

    def test_drive_and_pause(self):
        self.addCleanup(self.pause, False)
        cmd = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        twist = Twist()
        twist.linear.x = 0.5
        start = self.at_start.pose.pose.position.y
        for _ in range(20):
            cmd.publish(twist)
            rospy.sleep(0.1)
        moved = self.latest("ground_truth").pose.pose.position.y - start
        self.assertGreater(moved, 0.5)  # heading +y from the start pose
        cmd.publish(twist)  # the last command before the pause
        self.pause(True)
        time.sleep(0.3)  # the pause takes hold
        paused_at = self.clock.messages[-1][1].clock
        time.sleep(0.5)  # the stretch watched, paused
        self.assertEqual(self.clock.messages[-1][1].clock, paused_at)
        before = self.latest("ground_truth").pose.pose.position.y
        self.pause(False)
        rospy.sleep(1.0)  # that command is 0.8 s old in wall time: the robot must not resume
        after = self.latest("ground_truth").pose.pose.position.y
        self.assertLess(after - before, 0.1)

    def test_set_pose_and_reset(self):
        self.assertFalse(self.set_pose(Pose2D(0.0, 0.0, 0.0)).success)  # inside the column
        self.assertFalse(self.set_pose(Pose2D(50.0, 0.0, 0.0)).success)
        # Centre free, body across the shelf's face: refused, not counted as a collision.
        overlap = self.set_pose(Pose2D(-10.1, 0.0, 0.0))
        self.assertFalse(overlap.success)
        self.assertIn("overlaps an obstacle", overlap.message)
        moved = time.monotonic()
        self.assertTrue(self.set_pose(Pose2D(8.0, -8.0, 0.0)).success)
        self.truth_at((8.0, -8.0), moved)
        reset = time.monotonic()
        self.reset()
        self.truth_at(START, reset)
        self.assertEqual(rospy.wait_for_message("collisions", UInt32, 10.0).data, 0)


if __name__ == "__main__":
    run_suite("test_sim", SimTest)
