<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>caa_mi_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the Cognitive Availability Aware Mixed-Initiative (CAA-MI) controller:
    level of autonomy state and requests, controller diagnostics, head pose and operator availability.</description>
  <maintainer email="caa-mi@example.org">CAA-MI developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
