# What a trial changes in the simulation (over sim.yaml), and why: every node of a trial is
# Python, and each message costs every subscriber a little. These rates keep what the
# controllers use (the navigation integrates a scan and ticks at 5 Hz, the MI controller at
# 5 Hz, the joystick and head pose at 20 Hz) at half the CPU per simulated second,
# so a trial runs faster than real time on two cores. trial.launch sim_overrides:="" drops them.
clock_rate: 20.0           # Hz of /clock (sim.yaml: 100); rospy timers fire on its ticks
laser_rate: 10.0           # Hz of the scan (sim.yaml: 20)
odometry_rate: 20.0        # Hz of odom, ground_truth and tf (sim.yaml: 50)
