<!--
  The experiment's protocol for one session, beside whatever robot runs (the simulation's
  navigation.launch, or a lab robot's robot.launch): the secondary task, the trial director
  (schedule of degradations, waypoints, end of the session), and optionally the presenter
  (the secondary task and the NASA-TLX form as a web page for a person) and the recorder.
  Nothing of the simulation: trial.launch, human_trial.launch and baseline.launch include it.
  A trial needs world: a YAML with the waypoints list (a simulated world, or the lab's site).
  The director ends the session and exits; it is required, so the whole launch ends with it.
-->
<launch>
  <arg name="session" default="trial" doc="trial, or baseline (the secondary task alone, no robot)"/>
  <arg name="operator" default="human" doc="human or simulated (recorded in trial/info)"/>
  <arg name="controller" default="caa_mi" doc="caa_mi, mi or an FLL file (baseline: baseline)"/>
  <arg name="participant" default="1"/>
  <arg name="seed" default="1" doc="draws the schedule of degradations and the secondary task's questions"/>
  <arg name="participant_file" default="" doc="simulated operator: its participant.yaml, recorded in trial/info"/>
  <arg name="world" default="" doc="trial: a YAML with the waypoints list, positions in the map frame"/>
  <arg name="waypoints" default="0" doc="visit the first N waypoints; 0: all"/>
  <arg name="timeout" default="600" doc="s (of sim time, where there is one) before the trial ends as timed out"/>
  <arg name="secondary_duration" default="60" doc="s of the secondary task"/>
  <arg name="noise_windows" default="1" doc="laser-noise windows in a trial"/>
  <arg name="overlap" default="nested" doc="how the noise windows lie against the secondary task: nested, partial, independent or area"/>
  <arg name="max_rotation" default="180" doc="deg: the secondary task's largest rotation, its difficulty"/>
  <arg name="secondary_earliest" default="35" doc="s after the start: earliest start of the secondary task"/>
  <arg name="secondary_latest" default="110" doc="s after the start: latest start of the secondary task"/>
  <arg name="noise_period" default="15" doc="s of laser noise"/>
  <arg name="degradations" default="true" doc="false: no noise and no secondary task"/>
  <arg name="start_on_request" default="false" doc="trial_start waits for trial/start (the experimenter's console)"/>
  <arg name="experimenter_degradations" default="false" doc="the experimenter fires the drawn schedule from the console"/>
  <arg name="ground_truth" default="ground_truth" doc="nav_msgs/Odometry of the robot in the waypoints' frame"/>
  <arg name="stimuli" default="" doc="a stimulus set (make_stimuli) the secondary task draws from; empty: drawn freely"/>
  <arg name="presenter" default="false" doc="serve the pairs and the TLX form to a person (needs stimuli)"/>
  <arg name="port" default="8080" doc="the presenter's and the TLX form's port"/>
  <arg name="bind" default="127.0.0.1" doc="the presenter's address: loopback, or a LAN address for a tablet"/>
  <arg name="allowed_hosts" default="" doc="the presenter's extra Host names or addresses, comma-separated (a tablet on the LAN)"/>
  <arg name="allowed_origins" default="" doc="other origins (http://host:port) whose pages may post to the presenter, comma-separated"/>
  <arg name="tlx_file" default="$(optenv HOME /tmp)/caa_mi_trials/tlx.csv" doc="where the TLX form appends ratings"/>
  <arg name="record" default="false" doc="record the session's bag"/>
  <arg name="bag" default="$(optenv HOME /tmp)/caa_mi_trials/participant_$(arg participant)_seed_$(arg seed).bag"/>
  <arg name="record_camera" default="false" doc="also record the robot's camera"/>
  <arg name="record_min_free" default="100" doc="MB the bag's disk needs free to start recording (trial_recorder --min-free)"/>

  <node pkg="caa_mi_experiment" type="secondary_task" name="secondary_task" output="screen">
    <rosparam command="load" file="$(find caa_mi_experiment)/config/secondary_task.yaml"/>
    <param name="session" value="$(arg session)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="duration" value="$(arg secondary_duration)"/>
    <param name="max_rotation" value="$(arg max_rotation)"/>
    <param name="stimuli" value="$(arg stimuli)"/>
  </node>

  <node if="$(arg presenter)" pkg="caa_mi_experiment" type="secondary_task_presenter"
        name="secondary_task_presenter" output="screen" required="true">
    <param name="stimuli" value="$(arg stimuli)"/>
    <param name="tlx_file" value="$(arg tlx_file)"/>
    <param name="port" value="$(arg port)"/>
    <param name="bind" value="$(arg bind)"/>
    <param name="allowed_hosts" value="$(arg allowed_hosts)"/>
    <param name="allowed_origins" value="$(arg allowed_origins)"/>
    <param name="participant" value="$(arg participant)"/>
    <param name="controller" value="$(arg controller)"/>
  </node>

  <node pkg="caa_mi_experiment" type="trial_director" name="trial_director" output="screen" required="true">
    <rosparam command="load" file="$(find caa_mi_experiment)/config/director.yaml"/>
    <remap from="ground_truth" to="$(arg ground_truth)"/>
    <param name="session" value="$(arg session)"/>
    <param name="participant" value="$(arg participant)"/>
    <param name="controller" value="$(arg controller)"/>
    <param name="operator" value="$(arg operator)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="world" value="$(arg world)"/>
    <param name="participant_file" value="$(arg participant_file)"/>
    <param name="waypoint_count" value="$(arg waypoints)"/>
    <param name="timeout" value="$(arg timeout)"/>
    <param name="degradations" value="$(arg degradations)"/>
    <param name="secondary_duration" value="$(arg secondary_duration)"/>
    <param name="secondary_earliest" value="$(arg secondary_earliest)"/>
    <param name="secondary_latest" value="$(arg secondary_latest)"/>
    <param name="noise_period" value="$(arg noise_period)"/>
    <param name="noise_windows" value="$(arg noise_windows)"/>
    <param name="overlap" value="$(arg overlap)"/>
    <param name="max_rotation" value="$(arg max_rotation)"/>
    <param name="start_on_request" value="$(arg start_on_request)"/>
    <param name="experimenter_degradations" value="$(arg experimenter_degradations)"/>
  </node>

  <!-- Required: a recording that stops (a full disk) ends the session at once, saying why. -->
  <node if="$(arg record)" pkg="caa_mi_experiment" type="trial_recorder" name="trial_recorder"
        args="--bag $(arg bag) --camera $(arg record_camera) --min-free $(arg record_min_free)"
        output="log" required="true"/>
</launch>
