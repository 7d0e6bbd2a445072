"""CAA-MI: Cognitive Availability Aware Mixed-Initiative control of a remote mobile robot.

The modules of this package are the ROS-free core: they never import rospy, so they run and
are tested without a ROS master. The nodes under ``nodes/`` convert messages and call them.
"""
