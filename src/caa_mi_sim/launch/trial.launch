<!--
  One trial of the experiment: simulation, both navigation instances, laser noise, the
  mixer, teleoperation, the MI / CAA-MI controller, and caa_mi_experiment's protocol (the
  secondary task, the trial director: schedule of degradations, waypoints, end of the trial;
  optionally the presenter and the recorder), and optionally the operator's display. The same file serves a person and the simulated operator:
    roslaunch launch/trial.launch operator:=human webcam:=true rviz:=true record:=true
    roslaunch launch/trial.launch operator:=simulated controller:=mi real_time_factor:=0
  (run_trial does the second with its own master and collects bag and metrics).
  A person without a webcam: CAA-MI has no availability and evaluates the MI rules (it says
  so). The trial ends when every waypoint is visited or at the timeout; the director then
  exits and the whole launch with it.
-->
<launch>
  <arg name="operator" default="human" doc="human (joystick, optional webcam) or simulated"/>
  <arg name="controller" default="caa_mi" doc="caa_mi, mi or an FLL file"/>
  <arg name="participant" default="1"/>
  <arg name="seed" default="1" doc="draws the schedule of degradations (and the simulated operator's choices)"/>
  <arg name="participant_file" default="" doc="simulated operator: participant.yaml; empty: drawn from participant"/>
  <arg name="population_seed" default="0" doc="simulated operator: which population participant N is drawn from"/>
  <arg name="waypoints" default="0" doc="visit the first N waypoints; 0: all"/>
  <arg name="timeout" default="600" doc="s of sim time before the trial ends as timed out"/>
  <arg name="secondary_duration" default="60" doc="s of the secondary task"/>
  <arg name="noise_windows" default="1" doc="laser-noise windows in a trial"/>
  <arg name="overlap" default="nested" doc="how the noise windows lie against the secondary task: nested, partial, independent or area"/>
  <arg name="max_rotation" default="180" doc="deg: the secondary task's largest rotation, its difficulty"/>
  <arg name="secondary_earliest" default="35" doc="s after the start: earliest start of the secondary task"/>
  <arg name="secondary_latest" default="110" doc="s after the start: latest start of the secondary task"/>
  <arg name="noise_period" default="15" doc="s of laser noise"/>
  <arg name="degradations" default="true" doc="false: no noise and no secondary task"/>
  <arg name="record" default="false" doc="record the trial's bag"/>
  <arg name="bag" default="$(optenv HOME /tmp)/caa_mi_trials/participant_$(arg participant)_seed_$(arg seed).bag"/>
  <arg name="record_camera" default="false" doc="also record the robot's camera"/>
  <arg name="record_min_free" default="100" doc="MB the bag's disk needs free to start recording (trial_recorder --min-free)"/>
  <arg name="world" default="$(find caa_mi_sim)/worlds/arena.yaml"/>
  <arg name="real_time_factor" default="1.0" doc="sim s per wall s; 0: as fast as possible"/>
  <arg name="camera" default="true" doc="the robot's camera"/>
  <arg name="sim_overrides" default="$(find caa_mi_sim)/config/trial_sim.yaml" doc="bridge parameters over sim.yaml; empty: none"/>
  <arg name="initial_level" default="teleop"/>
  <arg name="bridge_nice" default="0" doc="niceness of the simulation bridge: run_trial uses 5, so a full machine slows simulated time instead of starving the controller"/>
  <arg name="joystick" default="$(eval operator == 'human')" doc="the Linux joystick driver"/>
  <arg name="joy_dev" default="/dev/input/js0"/>
  <arg name="webcam" default="false" doc="human: the operator's webcam, head pose and availability"/>
  <arg name="webcam_device" default="0"/>
  <arg name="attention_calibration" default=""/>
  <arg name="rviz" default="false" doc="the operator's display"/>
  <arg name="stimuli" default="" doc="a stimulus set (make_stimuli) the secondary task draws from; empty: drawn freely"/>
  <arg name="start_on_request" default="false" doc="trial_start waits for trial/start (the experimenter's console)"/>
  <arg name="experimenter_degradations" default="false" doc="the experimenter fires the drawn schedule from the console"/>
  <arg name="presenter" default="false" doc="serve the secondary task's pairs and the TLX form to a person (needs stimuli)"/>
  <arg name="port" default="8080" doc="the presenter's and the TLX form's port"/>
  <arg name="bind" default="127.0.0.1" doc="the presenter's address: loopback, or a LAN address for a tablet"/>
  <arg name="allowed_hosts" default="" doc="the presenter's extra Host names or addresses, comma-separated (a tablet on the LAN)"/>
  <arg name="allowed_origins" default="" doc="other origins (http://host:port) whose pages may post to the presenter, comma-separated"/>
  <arg name="tlx_file" default="$(optenv HOME /tmp)/caa_mi_trials/tlx.csv" doc="where the TLX form appends ratings"/>

  <include file="$(dirname)/navigation.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="nav_cmd_vel" value="cmd_vel_nav"/>
    <arg name="sim_overrides" value="$(arg sim_overrides)"/>
    <arg name="noise_period" value="$(arg noise_period)"/>
    <arg name="noise_seed" value="$(arg seed)"/>
    <arg name="bridge_nice" value="$(arg bridge_nice)"/>
  </include>

  <include file="$(find caa_mi)/launch/controller.launch">
    <arg name="rule_base" value="$(arg controller)"/>
    <arg name="initial_level" value="$(arg initial_level)"/>
    <arg name="joystick" value="$(arg joystick)"/>
    <arg name="joy_dev" value="$(arg joy_dev)"/>
  </include>
  <param name="mi_controller/attention_calibration" value="$(arg attention_calibration)"/>

  <include if="$(arg webcam)" file="$(find caa_mi)/launch/operator.launch">
    <arg name="camera" value="$(arg webcam_device)"/>
    <arg name="attention_calibration" value="$(arg attention_calibration)"/>
  </include>

  <group if="$(eval operator == 'simulated')">
    <node pkg="caa_mi_sim" type="simulated_operator" name="simulated_operator" output="screen">
      <rosparam command="load" file="$(find caa_mi)/config/teleop.yaml"/>
      <rosparam command="load" file="$(find caa_mi_sim)/config/simulated_operator.yaml"/>
      <param name="profile" value="$(arg participant_file)"/>
      <param name="participant" value="$(arg participant)"/>
      <param name="population_seed" value="$(arg population_seed)"/>
      <param name="seed" value="$(arg seed)"/>
    </node>
    <!-- The real availability filter runs on the simulated operator's head pose. -->
    <node pkg="caa_mi" type="availability" name="availability" output="screen">
      <rosparam command="load" file="$(find caa_mi)/config/availability.yaml"/>
      <param name="attention_calibration" value="$(arg attention_calibration)"/>
    </node>
  </group>

  <include file="$(find caa_mi_experiment)/launch/protocol.launch">
    <arg name="operator" value="$(arg operator)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="participant" value="$(arg participant)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="participant_file" value="$(arg participant_file)"/>
    <arg name="world" value="$(arg world)"/>
    <arg name="waypoints" value="$(arg waypoints)"/>
    <arg name="timeout" value="$(arg timeout)"/>
    <arg name="secondary_duration" value="$(arg secondary_duration)"/>
    <arg name="noise_windows" value="$(arg noise_windows)"/>
    <arg name="overlap" value="$(arg overlap)"/>
    <arg name="max_rotation" value="$(arg max_rotation)"/>
    <arg name="secondary_earliest" value="$(arg secondary_earliest)"/>
    <arg name="secondary_latest" value="$(arg secondary_latest)"/>
    <arg name="noise_period" value="$(arg noise_period)"/>
    <arg name="degradations" value="$(arg degradations)"/>
    <arg name="start_on_request" value="$(arg start_on_request)"/>
    <arg name="experimenter_degradations" value="$(arg experimenter_degradations)"/>
    <arg name="stimuli" value="$(arg stimuli)"/>
    <arg name="presenter" value="$(arg presenter)"/>
    <arg name="port" value="$(arg port)"/>
    <arg name="bind" value="$(arg bind)"/>
    <arg name="allowed_hosts" value="$(arg allowed_hosts)"/>
    <arg name="allowed_origins" value="$(arg allowed_origins)"/>
    <arg name="tlx_file" value="$(arg tlx_file)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
    <arg name="record_camera" value="$(arg record_camera)"/>
    <arg name="record_min_free" value="$(arg record_min_free)"/>
  </include>

  <include if="$(arg rviz)" file="$(find caa_mi)/launch/display.launch"/>
</launch>
