<!--
  The operator's side of CAA-MI: webcam, head pose (torch CNNs) and availability.
    roslaunch launch/operator.launch camera:=/dev/video0
    roslaunch launch/operator.launch camera:=session.mp4 attention_calibration:=$HOME/attention.yaml
  The face images stay inside this launch file's nodes; record only head_pose and
  availability. Set debug_image:=true to see the landmarks (opt-in).
-->
<launch>
  <arg name="camera" default="0" doc="V4L2 index, /dev/videoN or a video file"/>
  <arg name="fps" default="30.0"/>
  <arg name="device" default="cpu" doc="the head pose's device: cpu or cuda"/>
  <arg name="executor" default="auto"
       doc="the head pose's networks: auto (OpenCV on the CPU, torch on CUDA), opencv, torch"/>
  <arg name="debug_image" default="false"/>
  <arg name="attention_calibration" default="" doc="YAML from calibrate_attention"/>

  <group ns="operator_camera">
    <node pkg="caa_mi" type="operator_camera" name="camera" output="screen">
      <rosparam command="load" file="$(find caa_mi)/config/camera.yaml"/>
      <param name="device" value="$(arg camera)"/>
      <param name="fps" value="$(arg fps)"/>
    </node>
  </group>

  <node pkg="caa_mi" type="head_pose" name="head_pose" output="screen">
    <param name="device" value="$(arg device)"/>
    <param name="executor" value="$(arg executor)"/>
    <param name="debug_image" value="$(arg debug_image)"/>
    <remap from="image" to="operator_camera/image_raw"/>
  </node>

  <node pkg="caa_mi" type="availability" name="availability" output="screen">
    <rosparam command="load" file="$(find caa_mi)/config/availability.yaml"/>
    <param name="attention_calibration" value="$(arg attention_calibration)"/>
  </node>
</launch>
