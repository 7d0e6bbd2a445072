<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>caa_mi_experiment</name>
  <version>0.1.0</version>
  <description>The protocol of CAA-MI's experiment, which a simulated and a human trial both
    run: the trial director (schedule of degradations, waypoints, end of the trial), the
    secondary task and its mental-rotation stimuli, the presenter and NASA-TLX form as a web
    page, the experimenter's console, bag recording, and the metrics, timeline and analysis
    (the paper's table, statistics and plots) of the recorded trials. Needs nothing of the
    simulation (caa_mi_sim).</description>
  <maintainer email="caa-mi@example.org">CAA-MI developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>caa_mi_msgs</depend>
  <exec_depend>caa_mi</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>genpy</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-selenium</test_depend>
</package>
