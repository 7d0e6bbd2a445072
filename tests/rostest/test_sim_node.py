#!/usr/bin/env python3
"""rostest: the simulation bridge publishes what a real robot would, in sim time."""
import math
import time
import unittest

import rospy
import rostest
import tf2_ros
from caa_mi_msgs.srv import SetRobotPose
from geometry_msgs.msg import Pose2D, PoseArray, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, LaserScan
from std_msgs.msg import UInt32
from std_srvs.srv import Empty, SetBool

from ros_helpers import Recorder

RATES = {"scan": 20.0, "odom": 50.0, "ground_truth": 50.0, "camera/image_raw": 10.0,
         "camera/camera_info": 10.0}
TYPES = {"scan": LaserScan, "odom": Odometry, "ground_truth": Odometry,
         "camera/image_raw": Image, "camera/camera_info": CameraInfo}


class SimTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim")
        cls.recorders = {topic: Recorder(topic, TYPES[topic]) for topic in RATES}
        cls.clock = Recorder("/clock", Clock)
        cls.buffer = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        for topic, recorder in cls.recorders.items():
            assert recorder.wait_for(lambda m: True, 30.0) is not None, topic

    def test_1_clock_advances_and_use_sim_time(self):
        self.assertTrue(rospy.get_param("/use_sim_time"))
        first = self.clock.wait_for(lambda m: True, 5.0).clock
        time.sleep(0.5)
        last = self.clock.messages[-1][1].clock
        self.assertGreater(last, first)
        stamps = [m.clock.to_sec() for _, m in self.clock.messages]
        self.assertEqual(stamps, sorted(stamps))

    def test_2_frames(self):
        scan = self.recorders["scan"].messages[-1][1]
        self.assertEqual(scan.header.frame_id, "laser")
        self.assertEqual(len(scan.ranges), 541)
        self.assertAlmostEqual(scan.angle_max - scan.angle_min, math.radians(270), places=5)
        odom = self.recorders["odom"].messages[-1][1]
        self.assertEqual((odom.header.frame_id, odom.child_frame_id), ("odom", "base_link"))
        truth = self.recorders["ground_truth"].messages[-1][1]
        self.assertEqual((truth.header.frame_id, truth.child_frame_id), ("map", "base_link"))
        image = self.recorders["camera/image_raw"].messages[-1][1]
        self.assertEqual((image.encoding, image.width, image.height), ("rgb8", 320, 240))
        self.assertEqual(image.header.frame_id, "camera_optical_frame")
        for _, msg in self.recorders["scan"].messages:  # stamped in sim time, not wall time
            self.assertLess(msg.header.stamp.to_sec(), 1e6)

    def test_3_tf_tree(self):
        for parent, child in (("map", "odom"), ("odom", "base_link"), ("map", "base_link"),
                              ("base_link", "laser"), ("base_link", "camera_optical_frame")):
            self.assertTrue(self.buffer.can_transform(parent, child, rospy.Time(0),
                                                      rospy.Duration(5.0)),
                            "no transform %s -> %s" % (parent, child))
        laser = self.buffer.lookup_transform("base_link", "laser", rospy.Time(0))
        self.assertAlmostEqual(laser.transform.translation.x, 0.35)
        robot = self.buffer.lookup_transform("map", "base_link", rospy.Time(0))
        self.assertAlmostEqual(robot.transform.translation.x, -8.0, places=2)
        self.assertAlmostEqual(robot.transform.translation.y, -9.0, places=2)

    def test_4_rates_in_sim_time(self):
        start = rospy.get_time()
        rospy.sleep(5.0)  # sim time
        end = rospy.get_time()
        for topic, rate in RATES.items():
            stamps = [m.header.stamp.to_sec() for _, m in self.recorders[topic].messages]
            inside = [s for s in stamps if start + 0.5 <= s < end - 0.5]
            measured = len(inside) / (end - start - 1.0)
            self.assertAlmostEqual(measured, rate, delta=0.1 * rate,
                                   msg="%s at %.1f Hz in sim time" % (topic, measured))

    def test_5_maps_and_waypoints_are_latched(self):
        static = rospy.wait_for_message("map", OccupancyGrid, 10.0)
        truth = rospy.wait_for_message("map_ground_truth", OccupancyGrid, 10.0)
        self.assertEqual((static.info.width, static.info.height), (480, 480))
        self.assertGreater(sum(v == 100 for v in truth.data), sum(v == 100 for v in static.data))
        waypoints = rospy.wait_for_message("waypoints", PoseArray, 10.0)
        self.assertEqual(len(waypoints.poses), 6)
        self.assertEqual(rospy.wait_for_message("collisions", UInt32, 10.0).data, 0)

    def test_6_drive_pause_set_pose_reset(self):
        cmd = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        twist = Twist()
        twist.linear.x = 0.5
        start = self.recorders["ground_truth"].messages[-1][1].pose.pose.position.y
        for _ in range(20):
            cmd.publish(twist)
            rospy.sleep(0.1)
        moved = self.recorders["ground_truth"].messages[-1][1].pose.pose.position.y - start
        self.assertGreater(moved, 0.5)  # heading +y from the start pose
        cmd.publish(twist)  # the last command before the pause
        rospy.ServiceProxy("sim_bridge/pause", SetBool)(True)
        time.sleep(0.3)
        paused_at = self.clock.messages[-1][1].clock
        time.sleep(0.5)
        self.assertEqual(self.clock.messages[-1][1].clock, paused_at)
        before = self.recorders["ground_truth"].messages[-1][1].pose.pose.position.y
        rospy.ServiceProxy("sim_bridge/pause", SetBool)(False)
        rospy.sleep(1.0)  # that command is 0.8 s old in wall time: the robot must not resume
        after = self.recorders["ground_truth"].messages[-1][1].pose.pose.position.y
        self.assertLess(after - before, 0.1)
        set_pose = rospy.ServiceProxy("sim_bridge/set_pose", SetRobotPose)
        self.assertFalse(set_pose(Pose2D(0.0, 0.0, 0.0)).success)  # inside the column
        self.assertFalse(set_pose(Pose2D(50.0, 0.0, 0.0)).success)
        # Centre free, body across the shelf's face: refused, not counted as a collision.
        overlap = set_pose(Pose2D(-10.1, 0.0, 0.0))
        self.assertFalse(overlap.success)
        self.assertIn("overlaps an obstacle", overlap.message)
        self.assertTrue(set_pose(Pose2D(8.0, -8.0, 0.0)).success)
        rospy.sleep(0.5)
        truth = self.recorders["ground_truth"].messages[-1][1].pose.pose.position
        self.assertAlmostEqual(truth.x, 8.0, places=2)
        rospy.ServiceProxy("sim_bridge/reset", Empty)()
        rospy.sleep(0.5)
        truth = self.recorders["ground_truth"].messages[-1][1].pose.pose.position
        self.assertAlmostEqual(truth.y, -9.0, places=2)


if __name__ == "__main__":
    rostest.rosrun("caa_mi_tests", "test_sim", SimTest)
