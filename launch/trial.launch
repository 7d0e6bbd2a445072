<!--
  One trial with a person at the controls: simulation, both navigation instances, laser
  noise, the mixer, joystick teleoperation, the MI / CAA-MI controller and, optionally, the
  operator's webcam and the rviz display.
    roslaunch launch/trial.launch rule_base:=caa_mi webcam:=true rviz:=true
  Without a webcam, CAA-MI has no availability and evaluates the MI rules (it says so).
-->
<launch>
  <arg name="world" default="$(find caa_mi_sim)/worlds/arena.yaml"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="camera" default="true" doc="the robot's camera"/>
  <arg name="rule_base" default="caa_mi" doc="caa_mi, mi or an FLL file"/>
  <arg name="initial_level" default="teleop"/>
  <arg name="joystick" default="true"/>
  <arg name="joy_dev" default="/dev/input/js0"/>
  <arg name="webcam" default="false" doc="run the operator's webcam, head pose and availability"/>
  <arg name="webcam_device" default="0"/>
  <arg name="attention_calibration" default=""/>
  <arg name="rviz" default="false"/>

  <include file="$(dirname)/navigation.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="nav_cmd_vel" value="cmd_vel_nav"/>
  </include>

  <include file="$(dirname)/controller.launch">
    <arg name="rule_base" value="$(arg rule_base)"/>
    <arg name="initial_level" value="$(arg initial_level)"/>
    <arg name="joystick" value="$(arg joystick)"/>
    <arg name="joy_dev" value="$(arg joy_dev)"/>
  </include>
  <param name="mi_controller/attention_calibration" value="$(arg attention_calibration)"/>

  <include if="$(arg webcam)" file="$(dirname)/operator.launch">
    <arg name="camera" value="$(arg webcam_device)"/>
    <arg name="attention_calibration" value="$(arg attention_calibration)"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(dirname)/../rviz/operator.rviz"/>
</launch>
