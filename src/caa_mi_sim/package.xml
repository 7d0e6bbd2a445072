<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>caa_mi_sim</name>
  <version>0.1.0</version>
  <description>The simulation of CAA-MI's experiment without Gazebo: the pybullet bridge (laser,
    odometry, camera, tf, clock) and its arena, move_base-like navigation and the idealized
    expert, laser noise injection, map server, the simulated operator, and the runners of a
    trial (run_trial) and of the counterbalanced experiment (run_experiment, Dask), which run
    caa_mi_experiment's protocol; the launch files of the simulation, the trials, the baseline
    and a lab robot (robot.launch, with this package's navigation as the expert).</description>
  <maintainer email="caa-mi@example.org">CAA-MI developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>caa_mi_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <exec_depend>caa_mi</exec_depend>
  <exec_depend>caa_mi_experiment</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>genpy</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>tf2_geometry_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-skimage</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- rosdep's pip key for pybullet (modules pybullet, pybullet_data); scripts/setup.sh skips
       it and pins pybullet in requirements.txt / requirements-noetic.txt -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <!-- pip only, no rosdep key exists (requirements.txt, requirements-noetic.txt): dask,
       distributed -->
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
