<?xml version="1.0"?>
<package format="2">
  <name>caa_mi</name>
  <version>0.1.0</version>
  <description>Cognitive Availability Aware Mixed-Initiative (CAA-MI) control of a remotely operated
    mobile robot: the fuzzy MI / CAA-MI level-of-autonomy controller, the command mixer, joystick
    teleoperation, a Linux joystick driver and offline replay of recorded trials.</description>
  <maintainer email="caa-mi@example.org">CAA-MI developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>caa_mi_msgs</depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <!-- pip, in the workspace's virtual environment (requirements.txt): pyfuzzylite, numpy -->
  <test_depend>rostest</test_depend>
</package>
