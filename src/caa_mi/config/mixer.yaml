# mixer: forwards the active level's command to the base.
teleop_timeout: 0.5        # s: a silent cmd_vel_teleop gives zero velocity
navigation_timeout: 0.5    # s: a silent cmd_vel_nav gives zero velocity
rate: 10.0                 # Hz: zero is repeated at this rate while the active source is silent
initial_level: teleop      # stop, teleop or autonomy
cancel_topics: [move_base/cancel]  # GoalID topics cancelled when the level becomes stop
lock_timeout: 0.0          # s: an e_stop lock (std_msgs/Bool) silent this long after it was heard engages; 0: never
quiet_when_idle: false     # true: after three zeros, send nothing while the level's source is silent (to sit above other inputs in twist_mux)
joystick_override: false   # true: a moving stick (cmd_vel_teleop) in autonomy switches to teleop, initiator operator
heartbeat_timeout: 0.0     # s: with the operator station on another machine, zero velocity while its operator_heartbeat (std_msgs/Empty) is silent this long, and before it is first heard; 0: off
