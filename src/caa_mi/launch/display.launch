<!--
  The operator's display: the operator_display node (LOA and robot status as a text marker
  above the robot, the robot's footprint) and rviz with rviz/operator.rviz. Start it next to
  a running navigation (navigation.launch or trial.launch):
    roslaunch launch/display.launch
  rviz:=false runs only the node, e.g. for an rviz on another machine. With a real
  move_base the plan is on move_base/<planner>/plan:
    roslaunch caa_mi display.launch plan:=move_base/GlobalPlanner/plan
-->
<launch>
  <arg name="rviz" default="true" doc="start rviz with the operator's configuration"/>
  <arg name="rviz_config" default="$(find caa_mi)/rviz/operator.rviz"/>
  <arg name="plan" default="move_base/plan" doc="the robot's global plan (nav_msgs/Path)"/>

  <node pkg="caa_mi" type="operator_display" name="operator_display" output="screen">
    <rosparam command="load" file="$(find caa_mi)/config/operator_display.yaml"/>
    <remap from="plan" to="$(arg plan)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
