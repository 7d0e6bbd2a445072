"""The lockstep trial engine: one trial of trial.launch run in one process on fixed steps of
sim time, with no ROS master and no transport (``run_trial --engine lockstep``).

Every node of the trial runs as its ROS node drives its core, on the same parameters:
caa_mi_sim.lockstep.launch reads trial.launch, with the arguments run_trial gives the ROS
engine, through roslaunch's own loader (config/*.yaml and the launch's overrides, as they
would go on the parameter server, and each node's remappings), and each node builds its
parameter dataclasses from them with caa_mi.parameters, as read_parameters does.

The schedule (caa_mi_sim.lockstep.engine runs it). One step is one physics step of the
bridge (physics_timestep, 0.01 s); in each step, in this order:

1. the simulation steps; when the bridge's clock schedule is due (clock_rate, 20 Hz in a
   trial), the clock ticks: /clock is published and every node's clock (what rospy's clock
   reads under /use_sim_time) moves to the new time;
2. every message published during the previous step is delivered, in the order it was
   published, each subscriber getting its own copy;
3. the bridge publishes what its schedules make due (odometry, ground truth and tf at
   odometry_rate, the scan at laser_rate, the camera at camera_rate, collisions);
4. on a clock tick, every node's timers that are due fire, in a fixed order: laser noise,
   move_base, expert_move_base, mixer, teleop, mi_controller, simulated_operator,
   availability, secondary_task, trial_director. Each timer runs at its node's rate
   (controller_frequency, the controller's rate, joy_rate, actionlib's 5 Hz status, ...)
   and fires on the first tick at or after each multiple of its period, as rospy's.

The modelled message delay is therefore one physics step (10 ms of sim time) per hop: a
message published at a step reaches its subscribers at the next, and what a callback
publishes on receipt (laser_noise's noisy scan, the mixer's forwarded command, the expert's
copy of a goal) one step later again. A callback reads the clock of its step (the last
tick, as in ROS). Nothing in the loop decides on the wall clock (the simulation's own
timings and run_trial's progress line and run block only measure it), and the only random
draws are the nodes' own seeded ones (the trial's seed): a seed gives the same bag and
metrics every run, however loaded the machine.

The bag (caa_mi_sim.lockstep.bus.Bag) holds exactly the topics the trial's recorder records
(config/record.yaml, the camera's with --camera), every message of each at the rate it is
published, /clock, tf, scan and odom included, stamped with the sim clock.
"""
