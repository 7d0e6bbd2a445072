#!/usr/bin/env python3
"""rostest: move_base reaches every waypoint of the arena without a collision; bad goals
abort with a reason; with laser noise the robot slows while the expert does not."""
import math
import time
import unittest

import rospy
from actionlib import SimpleGoalState
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from geometry_msgs.msg import PoseArray, Twist
from move_base_msgs.msg import MoveBaseActionResult
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool, UInt32
from std_srvs.srv import Trigger

from ros_helpers import Recorder, goal_at, run_suite, wait_for_navigation


#: A goal in these states still has a navigation's attention.
BUSY = (GoalStatus.PENDING, GoalStatus.ACTIVE, GoalStatus.PREEMPTING, GoalStatus.RECALLING)


class NavigationTest(unittest.TestCase):
    """Each test starts with no goal on either navigation and the laser noise off (setUp);
    the robot is wherever the last test left it, which none assumes."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_navigation")
        clients = wait_for_navigation()
        cls.client, cls.expert = clients["move_base"], clients["expert_move_base"]
        cls.waypoints = rospy.wait_for_message("waypoints", PoseArray, 30.0)
        cls.robot_cmd = Recorder("cmd_vel", Twist)
        cls.expert_cmd = Recorder("cmd_vel_expert", Twist)
        cls.expert_status = Recorder("expert_move_base/status", GoalStatusArray)
        cls.expert_results = Recorder("expert_move_base/result", MoveBaseActionResult)
        cls.noise = Recorder("laser_noise/active", Bool)
        cls.ground_truth = Recorder("ground_truth", Odometry)

    def setUp(self):
        # The expert drops a goal when the robot's is cancelled, not when it aborts.
        self.expert.cancel_all_goals()
        if self.client.simple_state != SimpleGoalState.DONE:
            self.client.cancel_all_goals()
            self.assertTrue(self.client.wait_for_result(rospy.Duration(20.0)),
                            "move_base kept the last test's goal")
        idle = self.expert_status.wait_for(
            lambda m: not any(s.status in BUSY for s in m.status_list), 20.0,
            since=time.monotonic())
        self.assertIsNotNone(idle, "the expert kept the last test's goal")
        self.assertIsNotNone(self.noise.latest(20.0), "no laser_noise/active")
        quiet = self.noise.wait_for(lambda m: not m.data, 30.0,
                                    since=self.noise.messages[-1][0])
        self.assertIsNotNone(quiet, "the laser noise stayed on")

    def trace(self, since):
        """The leg since ``since`` (wall) in a few words: the robot's pose every 2 s of
        ground truth and its mean command then, to tell a wedged robot from a dithering one."""
        poses = self.ground_truth.since(since)
        commands = self.robot_cmd.since(since)
        lines, next_at = [], 0.0
        for t, odometry in poses:
            if t < next_at:
                continue
            next_at = t + 2.0
            window = [m for u, m in commands if t - 2.0 <= u < t]
            mean = (sum(m.linear.x for m in window) / max(len(window), 1),
                    sum(m.angular.z for m in window) / max(len(window), 1))
            q, p = odometry.pose.pose.orientation, odometry.pose.pose.position
            yaw = math.degrees(2 * math.atan2(q.z, q.w))
            lines.append("t %.0f (%.2f, %.2f, %.0f deg) cmd %.2f, %.2f"
                         % (odometry.header.stamp.to_sec(), p.x, p.y, yaw, *mean))
        return "the leg: " + "; ".join(lines)

    def send(self, x, y, timeout):
        self.client.send_goal(goal_at(x, y))
        finished = self.client.wait_for_result(rospy.Duration(timeout))
        return finished, self.client.get_state(), self.client.get_goal_status_text()

    def test_every_waypoint_without_a_collision(self):
        start = time.monotonic()
        for i, pose in enumerate(self.waypoints.poses):
            leg = time.monotonic()
            finished, state, text = self.send(pose.position.x, pose.position.y, 180.0)
            self.assertTrue(finished, "waypoint %d not reached in time" % i)
            self.assertEqual(state, GoalStatus.SUCCEEDED, "waypoint %d: %s; %s"
                             % (i, text, self.trace(leg)))
        # The expert followed every goal sent to move_base (it plans from the robot's pose).
        # Each of its goals ends succeeded, or preempted by the next goal; the last one may
        # end a moment after the robot's.
        count = len(self.waypoints.poses)
        self.expert_results.wait_for(lambda m: len(self.expert_results.since(start)) >= count,
                                     10.0, since=start)
        self.assertEqual(len(self.expert_results.since(start)), count)
        self.assertEqual(rospy.wait_for_message("collisions", UInt32, 5.0).data, 0)

    def test_the_expert_takes_no_scan_the_robots_navigation_the_noisy_one(self):
        """navigation.launch gives the expert the ground-truth map alone (obstacle_layer
        false): the master shows it subscribed to no LaserScan; move_base to the noisy one."""
        import rosgraph
        master = rosgraph.Master(rospy.get_name())
        scans = {t for t, kind in master.getTopicTypes() if kind == "sensor_msgs/LaserScan"}
        subscribed = {node: {topic for topic, nodes in master.getSystemState()[1]
                             if topic in scans and node in nodes}
                      for node in ("/move_base", "/expert_move_base")}
        self.assertEqual(subscribed, {"/move_base": {"/scan_with_noise"},
                                      "/expert_move_base": set()})

    def test_bad_goals_abort_with_a_reason(self):
        for (x, y), reason in (((40.0, 0.0), "outside the map"),
                               ((0.0, 0.0), "in an obstacle")):
            finished, state, text = self.send(x, y, 20.0)
            self.assertTrue(finished)
            self.assertEqual(state, GoalStatus.ABORTED)
            self.assertIn(reason, text)
        # A goal whose orientation was left unset (all zero) is no goal "facing yaw 0".
        goal = goal_at(self.waypoints.poses[0].position.x, self.waypoints.poses[0].position.y)
        goal.target_pose.pose.orientation.w = 0.0
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(20.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.ABORTED)
        self.assertIn("not a unit quaternion", self.client.get_goal_status_text())

    def test_noise_slows_the_robot_not_the_expert(self):
        start = rospy.wait_for_message("ground_truth", Odometry, 5.0).pose.pose.position
        target = max((p.position for p in self.waypoints.poses),
                     key=lambda q: (q.x - start.x) ** 2 + (q.y - start.y) ** 2)
        rospy.ServiceProxy("laser_noise/trigger", Trigger)()
        began = rospy.get_time()
        wall = time.monotonic()
        self.client.send_goal(goal_at(target.x, target.y))
        rospy.sleep(12.0)  # the stretch measured: 12 s of sim time driving with the noise
        self.client.cancel_all_goals()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(10.0)))
        self.assertLess(rospy.get_time() - began, 15.5)  # all of it with the noise on
        robot = [abs(m.linear.x) for _, m in self.robot_cmd.since(wall)]
        expert = [abs(m.linear.x) for _, m in self.expert_cmd.since(wall)]
        self.assertTrue(expert, "the expert did not follow the goal sent to move_base")
        self.assertTrue(robot, "the robot's navigation sent nothing")
        robot_mean, expert_mean = sum(robot) / len(robot), sum(expert) / len(expert)
        rospy.loginfo("with noise from (%.1f, %.1f): robot %.3f m/s, expert %.3f m/s",
                      start.x, start.y, robot_mean, expert_mean)
        # The expert keeps driving (a stalled one averages near 0; turning toward the far
        # waypoint first, a loaded machine measured 0.198 once and a 2.0 GHz Xeon 0.125, its
        # planner two to three times slower), and the robot is slower.
        self.assertGreater(expert_mean, 0.1)
        self.assertLess(robot_mean, 0.75 * expert_mean)


if __name__ == "__main__":
    run_suite("test_navigation", NavigationTest)
