<!--
  One trial of the paper's experiment with a person at the controls of the simulated robot,
  as the paper ran it: trial.launch with operator:=human, the secondary task drawn from a
  stimulus set and shown by the presenter (a web page for the second screen), and the trial
  started and its degradations fired by the experimenter from the console, which runs in a
  terminal of its own (on a lab robot: caa_mi_experiment's human_trial.launch instead):
    rosrun caa_mi_experiment make_stimuli   (once, into ~/caa_mi_stimuli: see docs/)
    roslaunch caa_mi_sim sim_human_trial.launch participant:=P01 controller:=caa_mi webcam:=true
    rosrun caa_mi_experiment experimenter_console                                    (second terminal)
  then open http://127.0.0.1:8080/ full screen on the second screen, and
  http://127.0.0.1:8080/tlx after the trial. The bag goes to bag:= (record is on).
-->
<launch>
  <arg name="participant" default="1"/>
  <arg name="controller" default="caa_mi" doc="caa_mi or mi (the counterbalanced order's)"/>
  <arg name="seed" default="1" doc="draws the trial's schedule, which the console prompts for"/>
  <arg name="stimuli" default="$(optenv HOME /tmp)/caa_mi_stimuli" doc="the stimulus set from make_stimuli"/>
  <arg name="tlx_file" default="$(optenv HOME /tmp)/caa_mi_trials/tlx.csv" doc="where the TLX form appends ratings"/>
  <arg name="port" default="8080" doc="the presenter's and the TLX form's port"/>
  <arg name="bind" default="127.0.0.1" doc="the presenter's address: loopback, or a LAN address for a tablet"/>
  <arg name="allowed_hosts" default="" doc="the presenter's extra Host names or addresses, comma-separated (a tablet on the LAN)"/>
  <arg name="allowed_origins" default="" doc="other origins (http://host:port) whose pages may post to the presenter, comma-separated"/>
  <arg name="webcam" default="true" doc="the operator's webcam (CAA-MI's availability)"/>
  <arg name="webcam_device" default="0"/>
  <arg name="attention_calibration" default="" doc="YAML from calibrate_attention"/>
  <arg name="joystick" default="true"/>
  <arg name="joy_dev" default="/dev/input/js0"/>
  <arg name="rviz" default="true" doc="the operator's display"/>
  <arg name="camera" default="true" doc="the robot's camera in the display"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(optenv HOME /tmp)/caa_mi_trials/participant_$(arg participant)_$(arg controller).bag"/>
  <arg name="secondary_duration" default="60"/>
  <arg name="noise_windows" default="1" doc="laser-noise windows in a trial"/>
  <arg name="overlap" default="nested" doc="how the noise windows lie against the secondary task: nested, partial, independent or area"/>
  <arg name="max_rotation" default="180" doc="deg: the secondary task's largest rotation, its difficulty"/>
  <arg name="timeout" default="600"/>

  <include file="$(find caa_mi_sim)/launch/trial.launch">
    <arg name="operator" value="human"/>
    <arg name="participant" value="$(arg participant)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="stimuli" value="$(arg stimuli)"/>
    <arg name="start_on_request" value="true"/>
    <arg name="experimenter_degradations" value="true"/>
    <arg name="webcam" value="$(arg webcam)"/>
    <arg name="webcam_device" value="$(arg webcam_device)"/>
    <arg name="attention_calibration" value="$(arg attention_calibration)"/>
    <arg name="joystick" value="$(arg joystick)"/>
    <arg name="joy_dev" value="$(arg joy_dev)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
    <arg name="secondary_duration" value="$(arg secondary_duration)"/>
    <arg name="noise_windows" value="$(arg noise_windows)"/>
    <arg name="overlap" value="$(arg overlap)"/>
    <arg name="max_rotation" value="$(arg max_rotation)"/>
    <arg name="timeout" value="$(arg timeout)"/>
    <arg name="presenter" value="true"/>
    <arg name="tlx_file" value="$(arg tlx_file)"/>
    <arg name="port" value="$(arg port)"/>
    <arg name="bind" value="$(arg bind)"/>
    <arg name="allowed_hosts" value="$(arg allowed_hosts)"/>
    <arg name="allowed_origins" value="$(arg allowed_origins)"/>
  </include>
</launch>
