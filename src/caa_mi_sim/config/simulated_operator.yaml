# simulated_operator: the model of a person at the OCU. The joystick mapping is caa_mi's
# teleop.yaml, loaded into this node too, so the model presses what the teleop node reads.
profile: ""              # participant.yaml from run_trial; "" draws participant from population
population: ""           # a file, or "uncalibrated"; "": config/operator_population.yaml
participant: 1           # participant id (with population_seed: the same person every trial)
population_seed: 0
seed: 1                  # the trial's seed: the operator's moment-to-moment randomness
joy_rate: 20.0           # Hz, as a joystick driver publishes
head_pose_rate: 20.0     # Hz, as the vision node on a CPU; at most the trial clock's rate (trial_sim.yaml), or timers repeat stamps
front_sector: 0.5        # rad either side of ahead in which the laser shows obstacles close
map_frame: map
base_frame: base_link
