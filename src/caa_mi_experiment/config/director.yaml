# trial_director: one trial's start, schedule of degradations and end. trial.launch sets
# participant, controller, operator, seed, world, participant_file, waypoint_count and the
# two window lengths from its arguments.
participant: "1"
controller: caa_mi
operator: simulated          # simulated or human
session: trial               # trial, or baseline: the secondary task only, no robot
seed: 1                      # draws the schedule
world: ""                    # a YAML with the waypoints list (trial.launch: the simulated world); a trial needs one
participant_file: ""         # participant.yaml of the simulated operator, recorded in trial/info
waypoint_count: 0            # visit the first N waypoints; 0: all
waypoint_radius: 1.0         # m: the robot's centre within this of a waypoint visits it
secondary_min_leg: 5.0       # m of the leg ahead of the robot for the secondary task to start
timeout: 600.0               # s of sim time before the trial ends as timed out; 0: none
start_delay: 2.0             # s of sim time after everything is up before trial_start
degradations: true           # false: no laser noise and no secondary task
rate: 10.0                   # Hz of the director's checks
status_rate: 1.0             # Hz of trial/status
# The schedule, drawn from seed: the secondary task starts uniformly in
# [secondary_earliest, secondary_latest] s after trial_start; noise_windows laser-noise
# windows lie against it as overlap says (caa_mi_experiment.trial.ScheduleParameters):
# nested, each noise_offset_min to noise_offset_max s into its slot of the task (one window:
# ending inside it where it fits); partial, half in (1 or 2 windows); independent, at
# random over the span the task may occupy; area, on entering a region of the route.
secondary_earliest: 35.0
secondary_latest: 110.0
secondary_duration: 60.0     # s of the secondary task
noise_period: 15.0           # s of laser noise (laser_noise's noise_period: the same value)
noise_offset_min: 3.0        # s after the secondary task's start
noise_offset_max: 12.0
noise_windows: 1             # laser-noise windows in a trial
overlap: nested              # nested, partial, independent or area
max_rotation: 180.0          # deg: the secondary task's largest rotation (its max_rotation: the same value), recorded in the schedule
experimenter_degradations: false  # true: the schedule is drawn and published in trial/info, but the experimenter fires it (experimenter_console)
start_on_request: false      # true: trial_start waits for trial/start (std_msgs/Empty, the console's start key)
