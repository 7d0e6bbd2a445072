<!--
  The operator's PC as a second machine beside the robot: joystick teleoperation, the MI /
  CAA-MI controller, the webcam pipeline and the operator's display, on the robot's master.
  The robot runs robot.launch remote_station:=true (mixer, expert, recorder); on this PC:
    export ROS_MASTER_URI=http://ROBOT_IP:11311 ROS_IP=THIS_PC_IP
    roslaunch caa_mi operator_station.launch webcam:=true
  Teleop sends a heartbeat (operator_heartbeat) that the robot's mixer needs to move: when
  the link is lost, or this launch ends, the robot stops.
-->
<launch>
  <arg name="rule_base" default="caa_mi" doc="caa_mi, mi or the path of an FLL file"/>
  <arg name="joystick" default="true" doc="this project's Linux joystick driver; false with the standard joy node"/>
  <arg name="joy" default="joy" doc="sensor_msgs/Joy topic"/>
  <arg name="joy_dev" default="/dev/input/js0"/>
  <arg name="webcam" default="true" doc="the operator's webcam, head pose and availability"/>
  <arg name="webcam_device" default="0"/>
  <arg name="attention_calibration" default=""/>
  <arg name="availability" default="availability" doc="caa_mi_msgs/Availability topic"/>
  <arg name="base_cmd_vel" default="cmd_vel" doc="the robot base's velocity topic (the controller reads the robot's speed there)"/>
  <arg name="robot_move_base" default="move_base" doc="namespace of the robot's own move_base"/>
  <arg name="expert" default="expert_move_base" doc="namespace of the expert"/>
  <arg name="heartbeat_rate" default="10.0" doc="Hz of the heartbeat the robot's mixer waits for"/>
  <arg name="rviz" default="true" doc="the operator's rviz display"/>
  <arg name="plan" default="move_base/plan" doc="the robot's global plan, e.g. move_base/GlobalPlanner/plan"/>

  <include file="$(dirname)/controller.launch">
    <arg name="mixer" value="false"/>
    <arg name="rule_base" value="$(arg rule_base)"/>
    <arg name="joystick" value="$(arg joystick)"/>
    <arg name="joy" value="$(arg joy)"/>
    <arg name="joy_dev" value="$(arg joy_dev)"/>
    <arg name="base_cmd_vel" value="$(arg base_cmd_vel)"/>
    <arg name="robot_move_base" value="$(arg robot_move_base)"/>
    <arg name="expert" value="$(arg expert)"/>
    <arg name="availability" value="$(arg availability)"/>
    <arg name="heartbeat_rate" value="$(arg heartbeat_rate)"/>
  </include>
  <param name="mi_controller/attention_calibration" value="$(arg attention_calibration)"/>

  <include if="$(arg webcam)" file="$(dirname)/operator.launch">
    <arg name="camera" value="$(arg webcam_device)"/>
    <arg name="attention_calibration" value="$(arg attention_calibration)"/>
  </include>

  <include file="$(dirname)/display.launch">
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="plan" value="$(arg plan)"/>
  </include>
</launch>
