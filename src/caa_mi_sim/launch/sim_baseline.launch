<!--
  The paper's baseline in the simulation's clock, with the simulated operator answering (or
  a person, operator:=human presenter:=true): sim_clock, the simulated operator and the real
  availability filter on its head pose, and caa_mi_experiment's baseline.launch (the
  secondary task alone, no robot).
    roslaunch caa_mi_sim sim_baseline.launch participant:=3 record:=true real_time_factor:=0
  run_trial with its baseline option does it with its own master, bag and metrics.
-->
<launch>
  <arg name="operator" default="simulated" doc="simulated, or human (at the presenter)"/>
  <arg name="participant" default="1"/>
  <arg name="seed" default="1"/>
  <arg name="participant_file" default=""/>
  <arg name="population_seed" default="0"/>
  <arg name="secondary_duration" default="60"/>
  <arg name="max_rotation" default="180" doc="deg: the secondary task's largest rotation, its difficulty"/>
  <arg name="real_time_factor" default="1.0" doc="sim s per wall s; 0: as fast as possible"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="$(optenv HOME /tmp)/caa_mi_trials/participant_$(arg participant)_baseline.bag"/>
  <arg name="record_min_free" default="100" doc="MB the bag's disk needs free to start recording (trial_recorder --min-free)"/>
  <arg name="attention_calibration" default=""/>
  <arg name="stimuli" default="" doc="a stimulus set (make_stimuli) the secondary task draws from"/>
  <arg name="presenter" default="false" doc="serve the pairs to a person (needs stimuli); the session then starts from the experimenter's console"/>
  <arg name="port" default="8080" doc="the presenter's port"/>
  <arg name="bind" default="127.0.0.1" doc="the presenter's address: loopback, or a LAN address for a tablet"/>
  <arg name="allowed_hosts" default="" doc="the presenter's extra Host names or addresses, comma-separated (a tablet on the LAN)"/>
  <arg name="allowed_origins" default="" doc="other origins (http://host:port) whose pages may post to the presenter, comma-separated"/>
  <arg name="tlx_file" default="$(optenv HOME /tmp)/caa_mi_trials/tlx.csv" doc="where the TLX form appends ratings"/>

  <param name="/use_sim_time" value="true"/>
  <node pkg="caa_mi_sim" type="sim_clock" name="sim_clock" required="true">
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
  </node>

  <group if="$(eval operator == 'simulated')">
    <node pkg="caa_mi_sim" type="simulated_operator" name="simulated_operator" output="screen">
      <rosparam command="load" file="$(find caa_mi)/config/teleop.yaml"/>
      <rosparam command="load" file="$(find caa_mi_sim)/config/simulated_operator.yaml"/>
      <param name="profile" value="$(arg participant_file)"/>
      <param name="participant" value="$(arg participant)"/>
      <param name="population_seed" value="$(arg population_seed)"/>
      <param name="seed" value="$(arg seed)"/>
    </node>
    <node pkg="caa_mi" type="availability" name="availability" output="screen">
      <rosparam command="load" file="$(find caa_mi)/config/availability.yaml"/>
      <param name="attention_calibration" value="$(arg attention_calibration)"/>
    </node>
  </group>

  <include file="$(find caa_mi_experiment)/launch/baseline.launch">
    <arg name="operator" value="$(arg operator)"/>
    <arg name="participant" value="$(arg participant)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="participant_file" value="$(arg participant_file)"/>
    <arg name="secondary_duration" value="$(arg secondary_duration)"/>
    <arg name="max_rotation" value="$(arg max_rotation)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
    <arg name="record_min_free" value="$(arg record_min_free)"/>
    <arg name="stimuli" value="$(arg stimuli)"/>
    <arg name="presenter" value="$(arg presenter)"/>
    <arg name="port" value="$(arg port)"/>
    <arg name="bind" value="$(arg bind)"/>
    <arg name="allowed_hosts" value="$(arg allowed_hosts)"/>
    <arg name="allowed_origins" value="$(arg allowed_origins)"/>
    <arg name="tlx_file" value="$(arg tlx_file)"/>
  </include>
</launch>
