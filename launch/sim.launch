<!--
  The simulation without Gazebo: map servers (static map and ground truth, both generated
  from the world file) and the pybullet bridge, headless.
    roslaunch launch/sim.launch real_time_factor:=0 camera:=false
-->
<launch>
  <arg name="world" default="$(find caa_mi_sim)/worlds/arena.yaml" doc="world YAML"/>
  <arg name="real_time_factor" default="1.0" doc="sim s per wall s; 0: as fast as possible"/>
  <arg name="camera" default="true" doc="render and publish the robot's camera"/>
  <arg name="gui" default="false" doc="open pybullet's own window"/>
  <arg name="overrides" default="" doc="a YAML of bridge parameters loaded over config/sim.yaml"/>

  <param name="/use_sim_time" value="true"/>

  <node pkg="caa_mi_sim" type="map_server" name="map_server" output="screen">
    <param name="world" value="$(arg world)"/>
  </node>
  <node pkg="caa_mi_sim" type="map_server" name="ground_truth_map_server" output="screen">
    <param name="world" value="$(arg world)"/>
    <param name="ground_truth" value="true"/>
    <remap from="map" to="map_ground_truth"/>
    <remap from="map_metadata" to="map_ground_truth_metadata"/>
    <remap from="static_map" to="static_map_ground_truth"/>
  </node>

  <node pkg="caa_mi_sim" type="sim_bridge" name="sim_bridge" output="screen" required="true">
    <rosparam command="load" file="$(find caa_mi_sim)/config/sim.yaml"/>
    <param name="world" value="$(arg world)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="camera" value="$(arg camera)"/>
    <param name="gui" value="$(arg gui)"/>
    <rosparam if="$(eval overrides != '')" command="load" file="$(arg overrides)"/>
  </node>
</launch>
