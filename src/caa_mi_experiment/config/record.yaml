# trial_recorder: what a trial's bag holds (rosbag record, lz4). Names are resolved in the
# recorder's namespace, so a trial under a namespace records its own topics. Face images
# are never recorded; the robot's camera only with record_camera: true.
compression: lz4
topics:
  # trial bookkeeping
  - trial/info
  - trial/events
  - trial/status
  # the controller and the level of autonomy
  - mi_controller/diagnostics
  - loa_state
  - loa_request
  # velocity commands
  - cmd_vel
  - cmd_vel_expert
  - cmd_vel_teleop
  - cmd_vel_nav
  - joy
  # the laser and its degradation
  - scan
  - scan_with_noise
  - laser_noise/active
  # the secondary task
  - secondary_task/question
  - secondary_task/answer
  - secondary_task/events
  # the operator's attention
  - head_pose
  - availability
  # goals, navigation status and plans
  - move_base_simple/goal
  - move_base/goal
  - move_base/cancel
  - move_base/status
  - move_base/result
  - move_base/plan
  - expert_move_base/status
  - expert_move_base/result
  - expert_move_base/plan
  # the robot
  - odom
  - ground_truth
  - collisions
  - waypoints
  - tf
  - tf_static
  - /clock
camera_topics:
  - camera/image_raw
  - camera/camera_info
