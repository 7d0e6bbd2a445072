"""The ROS interfaces of CAA-MI: each node class converts messages, reads parameters, owns
its timers and calls the ROS-free core in :mod:`caa_mi`. Only this subpackage imports rospy.
"""
