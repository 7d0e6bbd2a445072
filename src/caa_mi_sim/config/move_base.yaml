# move_base (and expert_move_base): names as move_base users know them.
global_frame: map
robot_base_frame: base_link
subscribe_simple_goal: true   # move_base_simple/goal; false for the expert, which follows
follow: ""                    # namespace of a navigation whose goals and cancels to copy
window_from_command: false    # true for the expert: its last command, not odom, is its velocity
# move_base
planner_frequency: 1.0        # Hz; also replans when the path is blocked
controller_frequency: 5.0     # Hz
planner_patience: 5.0         # s without a plan before the recoveries, then aborting
controller_patience: 15.0     # s without a valid command before recovering / aborting
oscillation_timeout: 10.0     # s without oscillation_distance of progress: stuck (0: never; the expert, which does not drive)
oscillation_distance: 0.5     # m
xy_goal_tolerance: 0.2        # m, the lab's
yaw_goal_tolerance: 0.1       # rad, the lab's
goal_timeout: 600.0           # s, 0 disables
recovery_rotation_speed: 0.6  # rad/s, rotate-in-place recovery
neutral_cost_factor: 3.0      # global planner: weight of the inflation cost against length
planner_coarse_factor: 3      # global planner: plans first on 3 x 3 cells (1: whole fine grid)
planner_corridor_width: 1.0   # m around the coarse plan searched on the fine grid
plan_hysteresis: 0.3          # a replan keeps its way round unless the other is over 30% cheaper (0: off)
recovery_behavior_enabled: true  # false: no recoveries, a stuck goal aborts (as move_base)
# costmap
inflation_radius: 0.7
cost_scaling_factor: 5.0
inscribed_radius: 0.4
obstacle_range: 2.5
raytrace_range: 3.0
track_unknown_space: false
obstacle_layer: true          # false: the costmap is the map alone (inflated), no scan subscribed
# local planner (DWA): the lab's DWAPlannerROS values (uob-erl/husky,
# husky_navigation/config/planner.yaml); the scoring biases are DWA's defaults, which it keeps
max_vel_x: 0.5
min_vel_x: 0.0
min_trans_vel: 0.1
min_rot_vel: 0.2
max_rot_vel: 0.9
acc_lim_x: 2.5
acc_lim_theta: 3.2            # the lab's acc_lim_th
sim_time: 2.0
sim_granularity: 0.025
vx_samples: 6
vth_samples: 20               # the lab's vtheta_samples
path_distance_bias: 32.0
goal_distance_bias: 24.0
occdist_scale: 0.01
forward_point_distance: 0.325
local_goal_distance: 2.5
footprint_length: 0.99        # m, checked along every rollout
footprint_width: 0.67
footprint_padding: 0.05
