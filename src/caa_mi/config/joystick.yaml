# joystick: Linux joystick device to sensor_msgs/Joy.
dev: /dev/input/js0
autorepeat_rate: 20.0      # Hz: Joy is republished this often while nothing changes
retry_period: 1.0          # s between attempts to open a missing device
frame_id: joy
