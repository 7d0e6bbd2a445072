# teleop: sensor_msgs/Joy to cmd_vel_teleop and LOA requests. Indices are 0-based.
rate: 10.0                 # Hz at which cmd_vel_teleop is published
linear_axis: 1             # left stick, vertical
linear_scale: 0.5          # m/s at full deflection
angular_axis: 0            # left stick, horizontal
angular_scale: 0.9         # rad/s at full deflection
deadzone: 0.15             # |axis| below this reads as zero; rescaled above it
button_teleop: 3           # press: switch to teleoperation (-1: none)
button_autonomy: 0         # press: switch to autonomy (-1: none)
button_stop: 4             # press: stop (-1: none)
enable_button: -1          # deadman button held to move (-1: none)
joy_timeout: 0.5           # s without Joy messages before the command is zero
heartbeat_rate: 0.0        # Hz: publish operator_heartbeat (std_msgs/Empty) for a mixer on the robot with heartbeat_timeout set (operator_station.launch); 0: off
