# The trial's progress, once a second while it runs.

Header header
float32 elapsed           # s of sim time since the trial started
uint32 waypoints_visited
uint32 waypoints_total
string next_waypoint      # "" once all are visited
uint8 level               # current LOA (caa_mi_msgs/LoaState)
bool done
string outcome            # "" while running; completed, timed_out or interrupted
