<!--
  One trial of the paper's experiment with a person at the controls, beside a robot that is
  already up: the protocol (protocol.launch) with the presenter for the second screen, the
  trial started and its degradations fired by the experimenter from the console, and the
  bag recorded. Nothing of the simulation; the robot side comes from its own launch:
    on a lab robot:   roslaunch caa_mi_sim robot.launch map:=... webcam:=true laser_noise:=true
                      roslaunch caa_mi_experiment human_trial.launch world:=$HOME/site.yaml ground_truth:=odom participant:=P01 controller:=mi
    in simulation:    roslaunch caa_mi_sim sim_human_trial.launch participant:=P01 controller:=mi
    rosrun caa_mi_experiment experimenter_console                           (second terminal)
  world: a YAML with the site's waypoints list, in the map frame. Then open
  http://127.0.0.1:8080/ full screen on the second screen, and http://127.0.0.1:8080/tlx after
  the trial. The trial ends when every waypoint is visited, at the timeout, or on x in the
  console; the director then exits and this launch with it.
-->
<launch>
  <arg name="participant" default="1"/>
  <arg name="controller" default="caa_mi" doc="caa_mi or mi (the counterbalanced order's), as the robot's controller runs"/>
  <arg name="seed" default="1" doc="draws the trial's schedule, which the console prompts for"/>
  <arg name="world" default="" doc="a YAML with the waypoints list (the site's, or a simulated world)"/>
  <arg name="waypoints" default="0" doc="visit the first N waypoints; 0: all"/>
  <arg name="ground_truth" default="ground_truth" doc="nav_msgs/Odometry of the robot in the waypoints' frame"/>
  <arg name="stimuli" default="$(optenv HOME /tmp)/caa_mi_stimuli" doc="the stimulus set from make_stimuli"/>
  <arg name="tlx_file" default="$(optenv HOME /tmp)/caa_mi_trials/tlx.csv" doc="where the TLX form appends ratings"/>
  <arg name="port" default="8080" doc="the presenter's and the TLX form's port"/>
  <arg name="bind" default="127.0.0.1" doc="the presenter's address: loopback, or a LAN address for a tablet"/>
  <arg name="allowed_hosts" default="" doc="the presenter's extra Host names or addresses, comma-separated (a tablet on the LAN)"/>
  <arg name="allowed_origins" default="" doc="other origins (http://host:port) whose pages may post to the presenter, comma-separated"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(optenv HOME /tmp)/caa_mi_trials/participant_$(arg participant)_$(arg controller).bag"/>
  <arg name="record_camera" default="false" doc="also record the robot's camera"/>
  <arg name="record_min_free" default="100" doc="MB the bag's disk needs free to start recording (trial_recorder --min-free)"/>
  <arg name="secondary_duration" default="60"/>
  <arg name="noise_windows" default="1" doc="laser-noise windows in a trial"/>
  <arg name="overlap" default="nested" doc="how the noise windows lie against the secondary task: nested, partial, independent or area"/>
  <arg name="max_rotation" default="180" doc="deg: the secondary task's largest rotation, its difficulty"/>
  <arg name="timeout" default="600"/>

  <include file="$(find caa_mi_experiment)/launch/protocol.launch">
    <arg name="operator" value="human"/>
    <arg name="participant" value="$(arg participant)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="world" value="$(arg world)"/>
    <arg name="waypoints" value="$(arg waypoints)"/>
    <arg name="ground_truth" value="$(arg ground_truth)"/>
    <arg name="timeout" value="$(arg timeout)"/>
    <arg name="secondary_duration" value="$(arg secondary_duration)"/>
    <arg name="noise_windows" value="$(arg noise_windows)"/>
    <arg name="overlap" value="$(arg overlap)"/>
    <arg name="max_rotation" value="$(arg max_rotation)"/>
    <arg name="start_on_request" value="true"/>
    <arg name="experimenter_degradations" value="true"/>
    <arg name="stimuli" value="$(arg stimuli)"/>
    <arg name="presenter" value="true"/>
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
</launch>
