"""Nodes for test_two_machines, one per side of the link.

robot:   prints "<wall time> <speed>" for every ground_truth message (the robot's true speed).
station: sends the robot's move_base two goals by actionlib: waypoint F, printing "reached
         <state>" when it ends, then waypoint A, printing "sent"; then waits to be stopped.
"""
import math
import sys
import time

import actionlib
import rospy
from geometry_msgs.msg import PoseArray
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry


def robot():
    rospy.init_node("speed_probe")
    rospy.Subscriber("ground_truth", Odometry, lambda msg: print(
        "%.3f %.4f" % (time.time(), math.hypot(msg.twist.twist.linear.x,
                                               msg.twist.twist.linear.y)), flush=True))
    rospy.spin()


def goal_at(pose):
    goal = MoveBaseGoal()
    goal.target_pose.header.frame_id = "map"
    goal.target_pose.pose.position = pose.position
    goal.target_pose.pose.orientation.w = 1.0
    return goal


def station():
    rospy.init_node("station_client")
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    if not client.wait_for_server(rospy.Duration(120.0)):
        print("no move_base", flush=True)
        return
    waypoints = rospy.wait_for_message("waypoints", PoseArray, 60.0).poses
    client.send_goal(goal_at(waypoints[5]))  # F, straight ahead of the start
    client.wait_for_result(rospy.Duration(200.0))
    print("reached %d %s" % (client.get_state(), client.get_goal_status_text()), flush=True)
    client.send_goal(goal_at(waypoints[0]))  # A, beyond F
    print("sent", flush=True)
    rospy.spin()


if __name__ == "__main__":
    {"robot": robot, "station": station}[sys.argv[1]]()
