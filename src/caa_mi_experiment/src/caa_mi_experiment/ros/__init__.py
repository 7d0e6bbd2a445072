"""The ROS interfaces of the experiment's protocol: the trial director, the secondary task,
the presenter and the experimenter's console. Only this subpackage imports rospy."""
