<?xml version="1.0"?>
<package format="2">
  <name>caa_mi_sim</name>
  <version>0.1.0</version>
  <description>Simulation side of CAA-MI: pybullet bridge, arena, move_base-like planners and the
    expert, laser noise, simulated operator, experiment runner and analysis.</description>
  <maintainer email="caa-mi@example.org">CAA-MI developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>caa_mi_msgs</depend>
  <exec_depend>caa_mi</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- pip, in the workspace's virtual environment (requirements.txt): pybullet, numpy -->
</package>
