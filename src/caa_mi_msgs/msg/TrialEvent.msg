# Something that happened in a trial, for the bag, the metrics and the timeline.
# name: trial_start, waypoint_visited (detail: the waypoint's name), laser_noise_start,
# secondary_task_start, trial_end (detail: completed, timed_out or interrupted).

Header header
string name
string detail
