"""The ROS interfaces of the simulation side; only this subpackage imports rospy."""
