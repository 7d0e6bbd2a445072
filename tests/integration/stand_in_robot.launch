<!-- The simulation standing in for a lab robot (in real time, as a robot runs) with its own
     move_base (on cmd_vel_nav), and robot.launch's robot side for an operator station on
     another machine. -->
<launch>
  <include file="$(find caa_mi_sim)/launch/sim.launch">
    <arg name="real_time_factor" value="1.0"/>
    <arg name="camera" value="false"/>
  </include>
  <!-- Queued publishers: the station's nodes subscribe to clock, odom and tf across the link. -->
  <param name="sim_bridge/publish_direct" value="false"/>
  <node pkg="caa_mi_sim" type="move_base" name="move_base" output="screen">
    <rosparam command="load" file="$(find caa_mi_sim)/config/move_base.yaml"/>
    <remap from="cmd_vel" to="cmd_vel_nav"/>
  </node>
  <include file="$(find caa_mi_sim)/launch/robot.launch">
    <arg name="world" value="$(find caa_mi_sim)/worlds/arena.yaml"/>
    <arg name="initial_level" value="autonomy"/>
    <arg name="remote_station" value="true"/>
  </include>
</launch>
