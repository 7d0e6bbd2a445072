<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>caa_mi</name>
  <version>0.1.0</version>
  <description>Cognitive Availability Aware Mixed-Initiative (CAA-MI) control of a remotely operated
    mobile robot, the part that runs with a real robot: the fuzzy MI / CAA-MI level-of-autonomy
    controller, the command mixer, joystick teleoperation and a Linux joystick driver, the
    operator's webcam, head pose (MediaPipe's networks in torch) and cognitive availability, the
    operator's rviz display, offline replay of recorded trials, its launch files (controller,
    operator, display, operator station) and the operator's rviz configuration. The
    experiment's protocol is caa_mi_experiment's.</description>
  <maintainer email="caa-mi@example.org">CAA-MI developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>caa_mi_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>genpy</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- rosdep's pip key for torch; scripts/setup.sh skips it and pins torch in
       requirements.txt / requirements-noetic.txt (the key installs it unpinned) -->
  <exec_depend>python3-pytorch-pip</exec_depend>
  <!-- pip only, no rosdep key exists (requirements.txt, requirements-noetic.txt):
       pyfuzzylite (module fuzzylite), tflite; and opencv-python-headless pinned over
       python3-opencv -->
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
