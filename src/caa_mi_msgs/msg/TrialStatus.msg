# The trial's progress, once a second while it runs.

# The outcomes (outcome; TrialEvent trial_end's detail).
string COMPLETED=completed
string TIMED_OUT=timed_out
string INTERRUPTED=interrupted

Header header
float32 elapsed           # s of sim time since the trial started
uint32 waypoints_visited
uint32 waypoints_total
string next_waypoint      # "" once all are visited
uint8 level               # current LOA (caa_mi_msgs/LoaState)
bool done
string outcome            # "" while running, then COMPLETED, TIMED_OUT or INTERRUPTED
