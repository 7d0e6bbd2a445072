<!--
  The operator's display: the operator_display node (LOA and robot status as a text marker
  above the robot, the robot's footprint) and rviz with rviz/operator.rviz. Start it next to
  a running navigation (navigation.launch or trial.launch):
    roslaunch launch/display.launch
  rviz:=false runs only the node, e.g. for an rviz on another machine.
-->
<launch>
  <arg name="rviz" default="true" doc="start rviz with the operator's configuration"/>
  <arg name="rviz_config" default="$(find caa_mi)/rviz/operator.rviz"/>

  <node pkg="caa_mi" type="operator_display" name="operator_display" output="screen">
    <rosparam command="load" file="$(find caa_mi)/config/operator_display.yaml"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
