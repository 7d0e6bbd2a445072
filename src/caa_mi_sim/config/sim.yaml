# sim_bridge: the pybullet arena and robot. The launch file's arguments override world,
# real_time_factor, camera and gui.
real_time_factor: 1.0      # sim s per wall s; 0 runs as fast as the machine allows
physics_timestep: 0.01     # s
odometry_rate: 50.0        # Hz: odom, ground_truth, tf
clock_rate: 100.0          # Hz of /clock in sim time (at most one per physics step)
odometry_noise: 0.0        # std of the wheel velocity noise, as a fraction of the velocity
camera: true
gui: false                 # pybullet's own window
map_frame: map
odom_frame: odom
base_frame: base_link
laser_frame: laser
camera_frame: camera_link
camera_optical_frame: camera_optical_frame   # frame of the image and camera_info (z forward, x right)
publish_direct: true       # clock, odom, ground_truth, tf and scan written to subscribers in the stepping thread (a third of the bridge's CPU); false when subscribers sit on other machines: a dead link then costs a queue, not a stall of the simulation
# The base (Husky-class differential drive).
max_linear: 1.0            # m/s; faster commands are clipped
max_angular: 2.0           # rad/s
linear_acceleration: 3.0   # m/s^2
angular_acceleration: 6.0  # rad/s^2
command_timeout: 0.5       # s: an older cmd_vel stops the robot
absurd_factor: 10.0        # commands beyond this times the maximum are rejected: robot stops
# The laser (SICK LMS1xx): 270 degrees, 0.5 degree steps = 541 beams.
laser_angle_min: -2.356194490192345
laser_angle_max: 2.356194490192345
laser_angle_increment: 0.008726646259971648
laser_range_min: 0.1
laser_range_max: 30.0
laser_rate: 20.0           # Hz
laser_x: 0.35              # mount on base_link (m)
laser_z: 0.4
# The camera.
camera_width: 320
camera_height: 240
camera_rate: 10.0          # Hz
camera_fov: 60.0           # vertical, degrees
camera_x: 0.45
camera_z: 0.6
camera_near: 0.05
camera_far: 30.0
