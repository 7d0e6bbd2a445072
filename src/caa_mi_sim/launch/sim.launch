<!--
  The simulation without Gazebo: the map server (the static map, generated from the world
  file) and the pybullet bridge (which also serves the ground-truth map), headless.
    roslaunch launch/sim.launch real_time_factor:=0 camera:=false
-->
<launch>
  <arg name="world" default="$(find caa_mi_sim)/worlds/arena.yaml" doc="world YAML"/>
  <arg name="real_time_factor" default="1.0" doc="sim s per wall s; 0: as fast as possible"/>
  <arg name="camera" default="true" doc="render and publish the robot's camera"/>
  <arg name="gui" default="false" doc="open pybullet's own window"/>
  <arg name="overrides" default="" doc="a YAML of bridge parameters loaded over config/sim.yaml"/>
  <arg name="nice" default="0" doc="niceness of the bridge; above 0 the nodes reading its clock get the CPU first on a full machine, which then slows simulated time rather than starving a node"/>

  <param name="/use_sim_time" value="true"/>

  <node pkg="caa_mi_sim" type="map_server" name="map_server" output="screen">
    <param name="world" value="$(arg world)"/>
  </node>

  <node pkg="caa_mi_sim" type="sim_bridge" name="sim_bridge" output="screen" required="true"
        launch-prefix="nice -n $(arg nice)">
    <rosparam command="load" file="$(find caa_mi_sim)/config/sim.yaml"/>
    <param name="world" value="$(arg world)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="camera" value="$(arg camera)"/>
    <param name="gui" value="$(arg gui)"/>
    <rosparam if="$(eval overrides != '')" command="load" file="$(arg overrides)"/>
  </node>
</launch>
