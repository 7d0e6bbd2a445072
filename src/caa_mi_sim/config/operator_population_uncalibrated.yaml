# The uncalibrated population of simulated operators (--population uncalibrated): the
# hand-drawn ranges that calibrate_population starts its fit from, and the package's default
# before the fit. Each participant's parameters are drawn uniformly from [low, high] (seeded
# by participant id and population seed, so participant N is the same simulated person in
# every trial). A model for exercising and comparing controllers, not a claim about people:
# the ranges are plausible, not measured. See docs/guide/experiment.md "The simulated
# operator" and caa_mi_sim/operator_profile.py.
drive_speed: [0.7, 1.0]            # fraction of full stick on a straight (x 0.5 m/s)
steering_gain: [1.2, 2.0]          # rad/s of turn per rad of heading error
lookahead: [0.9, 1.6]              # m along the displayed plan
stick_noise: [0.02, 0.08]          # std of the stick noise (fraction of full)
reaction_time: [0.4, 1.0]          # s from seeing to acting
count_time: [2.0, 4.5]             # s counting boxes at each waypoint
autonomy_preference: [0.3, 0.8]    # probability a leg is driven in autonomy
handover_probability: [0.6, 1.0]   # hands over to autonomy for the secondary task
takeover_probability: [0.3, 0.9]   # takes over in teleop when autonomy stalls
stall_patience: [3.0, 8.0]         # s of a visible stall before deciding to take over
answer_base_time: [2.0, 5.0]       # s, median response to a pair rotated by 0 deg
rotation_rate: [45.0, 75.0]        # deg/s of mental rotation (Shepard and Metzler: ~60)
answer_time_spread: [0.2, 0.4]     # log-normal sigma of the response time
accuracy: [0.85, 0.99]             # probability an answer to a 0 deg pair is right
accuracy_loss: [0.05, 0.3]         # ... less this per 180 deg of rotation
secondary_yaw: [40.0, 60.0]        # deg of head yaw on the secondary screen
secondary_left: 0.5                # probability the secondary screen is on the image's left
yaw_offset: [-4.0, 4.0]            # deg, straight ahead at the main screen
yaw_wander: [1.5, 4.0]             # deg, std of the head's slow wander
measurement_noise: [1.0, 2.5]      # deg, the vision's yaw noise per frame
head_turn_time: [0.2, 0.4]         # s, time constant of a head turn
dropout_yaw: [58.0, 75.0]          # deg beyond which the camera loses the face
dropout_rate: [0.0, 3.0]           # short face dropouts per minute
glance_probability: [0.1, 0.4]     # glances back at the main screen after an answer
glance_duration: [0.6, 1.6]        # s of a glance back
attention_pull: [0.3, 0.8]         # probability an LOA change pulls attention back
