<!--
  The operator-side control stack: mixer, joystick teleoperation and the MI / CAA-MI
  controller. On a lab robot, point the topics at the robot's own drivers, e.g.
    roslaunch launch/controller.launch base_cmd_vel:=/husky_velocity_controller/cmd_vel
  It expects a move_base (navigation) on move_base/ and the expert on expert_move_base/.
  Mixer, teleop and controller are required: if one of them ends (a mistyped rule base, a
  bad parameter), the whole launch ends with it rather than run a session without it.
  With the operator station on another machine, the robot runs this with
  operator_nodes:=false (the mixer only) and the station with mixer:=false
  (robot.launch and operator_station.launch do so).
-->
<launch>
  <arg name="rule_base" default="caa_mi" doc="caa_mi, mi or the path of an FLL file"/>
  <arg name="joystick" default="true" doc="start the Linux joystick driver"/>
  <arg name="joy_dev" default="/dev/input/js0" doc="joystick device"/>
  <arg name="initial_level" default="teleop" doc="stop, teleop or autonomy"/>
  <arg name="base_cmd_vel" default="cmd_vel" doc="velocity topic of the robot base"/>
  <arg name="nav_cmd_vel" default="cmd_vel_nav" doc="velocity topic of the navigation"/>
  <arg name="expert_cmd_vel" default="cmd_vel_expert" doc="velocity topic of the expert"/>
  <arg name="joy" default="joy" doc="sensor_msgs/Joy topic (this driver's, or the standard joy node's)"/>
  <arg name="robot_move_base" default="move_base" doc="namespace of the navigation whose goals stop cancels"/>
  <arg name="expert" default="expert_move_base" doc="namespace of the expert (its status)"/>
  <arg name="availability" default="availability" doc="caa_mi_msgs/Availability topic"/>
  <arg name="mixer" default="true" doc="start the mixer (false on an operator station)"/>
  <arg name="operator_nodes" default="true" doc="start teleop, joystick and controller (false on a robot with a remote station)"/>
  <arg name="heartbeat_timeout" default="0.0" doc="s of operator-station silence after which the mixer forces zero (0: off)"/>
  <arg name="heartbeat_rate" default="0.0" doc="Hz of the station's heartbeat from teleop (0: off)"/>

  <node if="$(arg mixer)" pkg="caa_mi" type="mixer" name="mixer" output="screen" required="true">
    <rosparam command="load" file="$(find caa_mi)/config/mixer.yaml"/>
    <param name="initial_level" value="$(arg initial_level)"/>
    <param name="heartbeat_timeout" value="$(arg heartbeat_timeout)"/>
    <rosparam param="cancel_topics" subst_value="true">[$(arg robot_move_base)/cancel]</rosparam>
    <remap from="cmd_vel" to="$(arg base_cmd_vel)"/>
    <remap from="cmd_vel_nav" to="$(arg nav_cmd_vel)"/>
  </node>

  <group if="$(arg operator_nodes)">
    <node pkg="caa_mi" type="teleop" name="teleop" output="screen" required="true">
      <rosparam command="load" file="$(find caa_mi)/config/teleop.yaml"/>
      <param name="heartbeat_rate" value="$(arg heartbeat_rate)"/>
      <remap from="joy" to="$(arg joy)"/>
    </node>

    <node if="$(arg joystick)" pkg="caa_mi" type="joystick" name="joystick" output="screen">
      <rosparam command="load" file="$(find caa_mi)/config/joystick.yaml"/>
      <param name="dev" value="$(arg joy_dev)"/>
      <remap from="joy" to="$(arg joy)"/>
    </node>

    <node pkg="caa_mi" type="mi_controller" name="mi_controller" output="screen" required="true">
      <rosparam command="load" file="$(find caa_mi)/config/controller.yaml"/>
      <param name="rule_base" value="$(arg rule_base)"/>
      <remap from="cmd_vel" to="$(arg base_cmd_vel)"/>
      <remap from="cmd_vel_expert" to="$(arg expert_cmd_vel)"/>
      <remap from="expert_move_base/status" to="$(arg expert)/status"/>
      <remap from="availability" to="$(arg availability)"/>
    </node>
  </group>
</launch>
