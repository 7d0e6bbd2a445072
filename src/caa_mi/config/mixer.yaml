# mixer: forwards the active level's command to the base.
teleop_timeout: 0.5        # s: a silent cmd_vel_teleop gives zero velocity
navigation_timeout: 0.5    # s: a silent cmd_vel_nav gives zero velocity
rate: 10.0                 # Hz: zero is repeated at this rate while the active source is silent
initial_level: teleop      # stop, teleop or autonomy
cancel_topics: [move_base/cancel]  # GoalID topics cancelled when the level becomes stop
