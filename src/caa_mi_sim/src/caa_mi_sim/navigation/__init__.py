"""move_base-like navigation, free of ROS: costmap, global and local planners, goals."""
