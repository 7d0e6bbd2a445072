"""CAA-MI's simulation side, free of ROS: world files and maps, the pybullet simulation,
the robot's drive. The nodes under ``nodes/`` wrap it (caa_mi_sim.ros)."""
