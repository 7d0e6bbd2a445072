<!--
  The paper's baseline: a secondary-task-only session, no robot. The secondary task runs for
  secondary_duration; a person answers at the presenter (the session starts when the
  experimenter presses s in experimenter_console), or, with presenter:=false, whoever answers
  on secondary_task/answer (the simulated operator of caa_mi_sim's sim_baseline.launch).
    roslaunch caa_mi_experiment baseline.launch participant:=P01 record:=true stimuli:=$HOME/caa_mi_stimuli
  Nothing of the simulation; times are the ROS clock's (wall time, or /clock where a
  simulation gives one).
-->
<launch>
  <arg name="operator" default="human" doc="human or simulated (recorded in trial/info)"/>
  <arg name="participant" default="1"/>
  <arg name="seed" default="1"/>
  <arg name="participant_file" default="" doc="simulated operator: its participant.yaml, recorded in trial/info"/>
  <arg name="secondary_duration" default="60"/>
  <arg name="max_rotation" default="180" doc="deg: the secondary task's largest rotation, its difficulty"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="$(optenv HOME /tmp)/caa_mi_trials/participant_$(arg participant)_baseline.bag"/>
  <arg name="record_min_free" default="100" doc="MB the bag's disk needs free to start recording (trial_recorder --min-free)"/>
  <arg name="stimuli" default="" doc="a stimulus set (make_stimuli) the secondary task draws from"/>
  <arg name="presenter" default="true" doc="serve the pairs to a person (needs stimuli); the session then starts from the experimenter's console"/>
  <arg name="port" default="8080" doc="the presenter's port"/>
  <arg name="bind" default="127.0.0.1" doc="the presenter's address: loopback, or a LAN address for a tablet"/>
  <arg name="allowed_hosts" default="" doc="the presenter's extra Host names or addresses, comma-separated (a tablet on the LAN)"/>
  <arg name="allowed_origins" default="" doc="other origins (http://host:port) whose pages may post to the presenter, comma-separated"/>
  <arg name="tlx_file" default="$(optenv HOME /tmp)/caa_mi_trials/tlx.csv" doc="where the TLX form appends ratings"/>

  <include file="$(find caa_mi_experiment)/launch/protocol.launch">
    <arg name="session" value="baseline"/>
    <arg name="operator" value="$(arg operator)"/>
    <arg name="controller" value="baseline"/>
    <arg name="participant" value="$(arg participant)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="participant_file" value="$(arg participant_file)"/>
    <arg name="secondary_duration" value="$(arg secondary_duration)"/>
    <arg name="max_rotation" value="$(arg max_rotation)"/>
    <arg name="start_on_request" value="$(arg presenter)"/>
    <arg name="stimuli" value="$(arg stimuli)"/>
    <arg name="presenter" value="$(arg presenter)"/>
    <arg name="port" value="$(arg port)"/>
    <arg name="bind" value="$(arg bind)"/>
    <arg name="allowed_hosts" value="$(arg allowed_hosts)"/>
    <arg name="allowed_origins" value="$(arg allowed_origins)"/>
    <arg name="tlx_file" value="$(arg tlx_file)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
    <arg name="record_min_free" value="$(arg record_min_free)"/>
  </include>
</launch>
