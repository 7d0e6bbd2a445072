# A population of simulated operators fitted by calibrate_population: the ranges
# of drive_speed, autonomy_preference, takeover_probability, count_time, answer_base_time, accuracy
# were moved to fit the paper's MI column and baseline (provenance, at the end).
# Each participant's parameters are drawn uniformly from [low, high].
drive_speed: [0.3557, 0.6557]
steering_gain: [1.2, 2.0]
lookahead: [0.9, 1.6]
stick_noise: [0.02, 0.08]
reaction_time: [0.4, 1.0]
count_time: [8.1027, 10.6027]
autonomy_preference: [0.3805, 0.8805]
handover_probability: [0.6, 1.0]
takeover_probability: [0.3715, 0.9715]
stall_patience: [3.0, 8.0]
answer_base_time: [1.2917, 4.2917]
rotation_rate: [45.0, 75.0]
answer_time_spread: [0.2, 0.4]
accuracy: [0.7188, 0.8588]
accuracy_loss: [0.05, 0.3]
secondary_yaw: [40.0, 60.0]
secondary_left: 0.5
yaw_offset: [-4.0, 4.0]
yaw_wander: [1.5, 4.0]
measurement_noise: [1.0, 2.5]
head_turn_time: [0.2, 0.4]
dropout_yaw: [58.0, 75.0]
dropout_rate: [0.0, 3.0]
glance_probability: [0.1, 0.4]
glance_duration: [0.6, 1.6]
attention_pull: [0.3, 0.8]
provenance:
  fitted_to:
  - mi
  - baseline
  fitted_parameters:
    drive_speed:
    - 0.35
    - 1.0
    autonomy_preference:
    - 0.05
    - 0.95
    takeover_probability:
    - 0.05
    - 0.95
    count_time:
    - 1.0
    - 10.0
    answer_base_time:
    - 1.0
    - 7.0
    accuracy:
    - 0.6
    - 1.0
  objective: 'sum over the targets of ((simulated - paper) / the paper''s standard error)^2:
    the standard error of a mean is SD / sqrt(8), of an SD it is SD / sqrt(2 (8 - 1)); a value
    near the number of targets is a fit as close as the paper''s own sampling error'
  objective_value: 34.7395
  z_per_target:
    mi completion_time_s mean: -3.37
    mi completion_time_s sd: -2.253
    mi loa_switches mean: 0.447
    mi ai_switches mean: 3.094
    mi secondary_correct mean: 0.137
    mi secondary_accuracy mean: -2.858
    baseline secondary_correct mean: 0.593
  data:
    source: the paper's table (MI column and baseline, 8 participants); its CAA-MI column is
      not used
    targets:
      mi completion_time_s mean:
        value: 242.0
        standard_error: 7.7075
      mi completion_time_s sd:
        value: 21.8
        standard_error: 5.8263
      mi loa_switches mean:
        value: 6.4
        standard_error: 1.3435
      mi ai_switches mean:
        value: 2.0
        standard_error: 0.5657
      mi secondary_correct mean:
        value: 7.6
        standard_error: 1.096
      mi secondary_accuracy mean:
        value: 84.2
        standard_error: 5.5154
      baseline secondary_correct mean:
        value: 8.6
        standard_error: 1.096
  achieved:
    mi completion_time_s mean: 216.025
    mi completion_time_s sd: 8.6758
    mi loa_switches mean: 7.0
    mi ai_switches mean: 3.75
    mi secondary_correct mean: 7.75
    mi secondary_accuracy mean: 68.4375
    baseline secondary_correct mean: 9.25
  participants_per_evaluation: 4
  seeds:
    sessions_base_seed: 1
    search_seed: 0
    population_seed: 0
  engine: lockstep
  waypoints: all
  search: scipy.optimize.differential_evolution, popsize 1, 1 generations after the first, 12
    evaluations logged (Maximum number of iterations has been exceeded.)
  base_population: uncalibrated
  base_population_sha256: 899c4fdc1cf4f7f867b5143a0131750ad6944d9bbe776d08afff7a1a865ead61
  commit: 01bde1d1c2128e7e8f1763e20c6cbe572283e58c
  written: '2026-12-18T17:30:24+00:00'
