<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>caa_mi_tests</name>
  <version>0.1.0</version>
  <description>Integration tests of CAA-MI: rostest suites that start the nodes and check what
    comes out of them. Not installed; run with scripts/run_tests.sh, or catkin_make run_tests.</description>
  <maintainer email="caa-mi@example.org">CAA-MI developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>caa_mi</exec_depend>
  <exec_depend>caa_mi_experiment</exec_depend>
  <exec_depend>caa_mi_msgs</exec_depend>
  <exec_depend>caa_mi_sim</exec_depend>
  <exec_depend>rostest</exec_depend>
  <test_depend>rostest</test_depend>
</package>
