<!--
  CAA-MI on a lab robot that already has its own drivers, scan, odometry, tf and move_base
  (REP 105 frames). Starts the operator-side stack beside them: mixer, teleop, the MI / CAA-MI
  controller, optionally the operator's webcam pipeline, laser noise and the trial recorder,
  and the expert: this project's move_base following the robot's own move_base (every goal
  and cancel sent to it), on the clean scan and a clean map of the site.
    roslaunch caa_mi_sim robot.launch map:=$HOME/maps/lab.yaml base_cmd_vel:=husky_velocity_controller/cmd_vel
  The robot's move_base must publish its velocity on nav_cmd_vel (remap its cmd_vel there), so
  that the mixer decides what reaches the base. With laser_noise:=true the robot's move_base
  must observe noisy_scan (set its observation source's topic to it); the expert keeps the
  clean scan.
  With the operator's PC as a second machine (remote_station:=true) this runs only the
  robot's side: mixer, expert, laser noise and recorder; the PC runs operator_station.launch
  (teleop, controller, webcam, display) on this robot's master. The mixer then stops the
  base whenever the station's heartbeat falls silent (a lost link), in autonomy too.
-->
<launch>
  <arg name="map" default="" doc="map_server YAML of the site for the expert (e.g. the lab's SLAM map)"/>
  <arg name="world" default="" doc="instead of map: a world YAML whose static map the expert uses (the simulation standing in for a robot)"/>
  <arg name="rule_base" default="caa_mi" doc="caa_mi, mi or the path of an FLL file"/>
  <arg name="initial_level" default="teleop" doc="stop, teleop or autonomy"/>
  <arg name="base_cmd_vel" default="cmd_vel" doc="velocity topic of the robot base"/>
  <arg name="nav_cmd_vel" default="cmd_vel_nav" doc="where the robot's move_base publishes velocity"/>
  <arg name="robot_move_base" default="move_base" doc="namespace of the robot's own move_base"/>
  <arg name="scan" default="scan" doc="the robot's (clean) laser scan"/>
  <arg name="odom" default="odom" doc="the robot's odometry"/>
  <arg name="laser_noise" default="false" doc="insert laser noise between scan and noisy_scan"/>
  <arg name="noisy_scan" default="scan_with_noise" doc="the noisy scan the robot's move_base observes"/>
  <arg name="noise_period" default="15.0" doc="s of laser noise per laser_noise/trigger"/>
  <arg name="joystick" default="true" doc="this project's Linux joystick driver; false with the standard joy node"/>
  <arg name="joy" default="joy" doc="sensor_msgs/Joy topic"/>
  <arg name="joy_dev" default="/dev/input/js0"/>
  <arg name="webcam" default="false" doc="the operator's webcam, head pose and availability"/>
  <arg name="webcam_device" default="0"/>
  <arg name="availability" default="availability" doc="caa_mi_msgs/Availability topic"/>
  <arg name="attention_calibration" default=""/>
  <arg name="expert" default="expert_move_base" doc="namespace of the expert"/>
  <arg name="global_frame" default="map"/>
  <arg name="robot_base_frame" default="base_link"/>
  <arg name="record" default="false" doc="record the session's bag"/>
  <arg name="bag" default="$(optenv HOME /tmp)/caa_mi_trials/robot_session.bag"/>
  <arg name="remote_station" default="false" doc="the operator station runs on another machine (operator_station.launch)"/>
  <arg name="heartbeat_timeout" default="$(eval 0.5 if remote_station else 0.0)" doc="s of station silence that stops the base (0: off)"/>

  <include file="$(find caa_mi)/launch/controller.launch">
    <arg name="rule_base" value="$(arg rule_base)"/>
    <arg name="initial_level" value="$(arg initial_level)"/>
    <arg name="joystick" value="$(arg joystick)"/>
    <arg name="joy_dev" value="$(arg joy_dev)"/>
    <arg name="base_cmd_vel" value="$(arg base_cmd_vel)"/>
    <arg name="nav_cmd_vel" value="$(arg nav_cmd_vel)"/>
    <arg name="expert_cmd_vel" value="cmd_vel_expert"/>
    <arg name="joy" value="$(arg joy)"/>
    <arg name="robot_move_base" value="$(arg robot_move_base)"/>
    <arg name="expert" value="$(arg expert)"/>
    <arg name="availability" value="$(arg availability)"/>
    <arg name="operator_nodes" value="$(eval not remote_station)"/>
    <arg name="heartbeat_timeout" value="$(arg heartbeat_timeout)"/>
  </include>
  <param unless="$(arg remote_station)" name="mi_controller/attention_calibration"
         value="$(arg attention_calibration)"/>

  <include if="$(eval webcam and not remote_station)" file="$(find caa_mi)/launch/operator.launch">
    <arg name="camera" value="$(arg webcam_device)"/>
    <arg name="attention_calibration" value="$(arg attention_calibration)"/>
  </include>

  <node if="$(arg laser_noise)" pkg="caa_mi_sim" type="laser_noise" name="laser_noise" output="screen">
    <rosparam command="load" file="$(find caa_mi_sim)/config/laser_noise.yaml"/>
    <param name="noise_period" value="$(arg noise_period)"/>
    <remap from="scan" to="$(arg scan)"/>
    <remap from="scan_with_noise" to="$(arg noisy_scan)"/>
  </node>

  <!-- The expert's clean map of the site, on a topic of its own beside the robot's map. -->
  <node pkg="caa_mi_sim" type="map_server" name="expert_map_server" output="screen">
    <param name="map" value="$(arg map)"/>
    <param name="world" value="$(arg world)"/>
    <param name="frame_id" value="$(arg global_frame)"/>
    <remap from="map" to="$(arg expert)/map"/>
    <remap from="map_metadata" to="$(arg expert)/map_metadata"/>
    <remap from="static_map" to="$(arg expert)/static_map"/>
  </node>

  <node pkg="caa_mi_sim" type="move_base" name="$(arg expert)" output="screen" required="true">
    <rosparam command="load" file="$(find caa_mi_sim)/config/move_base.yaml"/>
    <param name="follow" value="$(arg robot_move_base)"/>
    <param name="subscribe_simple_goal" value="false"/>
    <param name="window_from_command" value="true"/>
    <param name="global_frame" value="$(arg global_frame)"/>
    <param name="robot_base_frame" value="$(arg robot_base_frame)"/>
    <!-- The expert does not drive: the robot's progress is not its own to judge. -->
    <param name="oscillation_timeout" value="0.0"/>
    <remap from="map" to="$(arg expert)/map"/>
    <remap from="scan" to="$(arg scan)"/>
    <remap from="odom" to="$(arg odom)"/>
    <remap from="cmd_vel" to="cmd_vel_expert"/>
  </node>

  <node if="$(arg record)" pkg="caa_mi_experiment" type="trial_recorder" name="trial_recorder"
        args="--bag $(arg bag) --camera false" output="log"/>
</launch>
