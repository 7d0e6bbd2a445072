# Something that happened in a trial, for the bag, the metrics and the timeline.
# name is one of the constants below. The code of every package takes the names from here
# (string constants take the whole rest of their line: no comments after them).

# The trial started (detail: participant, controller and seed).
string TRIAL_START=trial_start
# The next waypoint was reached (detail: the waypoint's name).
string WAYPOINT_VISITED=waypoint_visited
# The laser noise was triggered (detail: its period).
string LASER_NOISE_START=laser_noise_start
# The secondary task was started (detail: its duration).
string SECONDARY_TASK_START=secondary_task_start
# The trial ended (detail: the outcome, one of TrialStatus's).
string TRIAL_END=trial_end
# A key the experimenter pressed at the console (detail: the key and what it did).
string EXPERIMENTER_KEY=experimenter_key

Header header
string name
string detail
