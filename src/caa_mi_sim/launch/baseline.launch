<!--
  The paper's baseline: a secondary-task-only session, no robot. The secondary task runs
  for secondary_duration; the operator (simulated, or a person at the presenter) answers.
    roslaunch launch/baseline.launch operator:=human record:=true presenter:=true stimuli:=$HOME/caa_mi_stimuli
  run_trial with its baseline option does it with the simulated operator, bag and metrics.
-->
<launch>
  <arg name="operator" default="human" doc="human or simulated"/>
  <arg name="participant" default="1"/>
  <arg name="seed" default="1"/>
  <arg name="participant_file" default=""/>
  <arg name="population_seed" default="0"/>
  <arg name="secondary_duration" default="60"/>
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

  <node pkg="caa_mi_experiment" type="secondary_task" name="secondary_task" output="screen">
    <rosparam command="load" file="$(find caa_mi_experiment)/config/secondary_task.yaml"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="duration" value="$(arg secondary_duration)"/>
    <param name="session" value="baseline"/>
    <param name="stimuli" value="$(arg stimuli)"/>
  </node>

  <node if="$(arg presenter)" pkg="caa_mi_experiment" type="secondary_task_presenter"
        name="secondary_task_presenter" output="screen" required="true">
    <param name="stimuli" value="$(arg stimuli)"/>
    <param name="port" value="$(arg port)"/>
    <param name="bind" value="$(arg bind)"/>
    <param name="allowed_hosts" value="$(arg allowed_hosts)"/>
    <param name="allowed_origins" value="$(arg allowed_origins)"/>
    <param name="tlx_file" value="$(arg tlx_file)"/>
    <param name="participant" value="$(arg participant)"/>
    <param name="controller" value="baseline"/>
  </node>

  <node pkg="caa_mi_experiment" type="trial_director" name="trial_director" output="screen" required="true">
    <rosparam command="load" file="$(find caa_mi_experiment)/config/director.yaml"/>
    <param name="session" value="baseline"/>
    <param name="participant" value="$(arg participant)"/>
    <param name="controller" value="baseline"/>
    <param name="operator" value="$(arg operator)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="participant_file" value="$(arg participant_file)"/>
    <param name="secondary_duration" value="$(arg secondary_duration)"/>
    <param name="start_on_request" value="$(arg presenter)"/>
  </node>

  <!-- Required: a recording that stops (a full disk) ends the session at once, saying why. -->
  <node if="$(arg record)" pkg="caa_mi_experiment" type="trial_recorder" name="trial_recorder"
        args="--bag $(arg bag) --min-free $(arg record_min_free)" output="log" required="true"/>
</launch>
