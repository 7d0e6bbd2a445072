<!--
  Simulation, maps, laser noise and both navigation instances, headless:
  move_base (the robot's own: static map, noisy laser) and expert_move_base (ground-truth
  map and no laser, follows every goal and cancel sent to move_base, never drives).
    roslaunch launch/navigation.launch real_time_factor:=0
-->
<launch>
  <arg name="world" default="$(find caa_mi_sim)/worlds/arena.yaml"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="camera" default="true"/>
  <arg name="gui" default="false"/>
  <arg name="sim_overrides" default="" doc="a YAML of bridge parameters loaded over config/sim.yaml"/>
  <arg name="nav_cmd_vel" default="cmd_vel_nav" doc="where the robot's navigation sends velocity"/>
  <arg name="noise_period" default="15.0" doc="s of laser noise per trigger"/>
  <arg name="noise_seed" default="-1" doc="seed of the laser noise; -1: a different noise each run"/>
  <arg name="bridge_nice" default="0" doc="niceness of the simulation bridge (see sim.launch)"/>

  <include file="$(dirname)/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="overrides" value="$(arg sim_overrides)"/>
    <arg name="nice" value="$(arg bridge_nice)"/>
  </include>

  <node pkg="caa_mi_sim" type="laser_noise" name="laser_noise" output="screen">
    <rosparam command="load" file="$(find caa_mi_sim)/config/laser_noise.yaml"/>
    <param name="noise_period" value="$(arg noise_period)"/>
    <param name="seed" value="$(arg noise_seed)"/>
  </node>

  <node pkg="caa_mi_sim" type="move_base" name="move_base" output="screen">
    <rosparam command="load" file="$(find caa_mi_sim)/config/move_base.yaml"/>
    <remap from="scan" to="scan_with_noise"/>
    <remap from="cmd_vel" to="$(arg nav_cmd_vel)"/>
  </node>

  <node pkg="caa_mi_sim" type="move_base" name="expert_move_base" output="screen">
    <rosparam command="load" file="$(find caa_mi_sim)/config/move_base.yaml"/>
    <param name="follow" value="move_base"/>
    <param name="subscribe_simple_goal" value="false"/>
    <!-- The expert does not drive: the robot's progress is not its own to judge. -->
    <param name="oscillation_timeout" value="0.0"/>
    <param name="window_from_command" value="true"/>
    <!-- The ground-truth map holds every obstacle a clean scan could see, so the expert's
         costmap is that map alone: a scan would add only the cells at obstacles' edges. -->
    <param name="obstacle_layer" value="false"/>
    <!-- Those costs never change, so the expert's plan cannot flip between ways round as
         the robot's does with the laser, and each of its replans stays a traceback
         (plan_hysteresis would add a search, about 13 ms, to each). -->
    <param name="plan_hysteresis" value="0.0"/>
    <remap from="map" to="map_ground_truth"/>
    <remap from="cmd_vel" to="cmd_vel_expert"/>
  </node>
</launch>
