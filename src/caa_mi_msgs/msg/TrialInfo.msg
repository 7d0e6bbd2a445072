# Who and what a trial is, published latched once at its start so the bag says it itself.

Header header
string participant        # participant id
string controller         # rule base: caa_mi, mi or an FLL path
uint32 seed               # seed of the schedule (and of the simulated operator)
string operator           # "simulated" or "human"
string world              # world file
string[] waypoints        # names of the waypoints to visit, in order
float32 waypoint_radius   # m: within this of a waypoint counts as visited
float32 timeout           # s of sim time after which the trial ends as timed out (0: none)
string schedule_yaml      # the drawn schedule of degradations (YAML)
string participant_yaml   # the simulated operator's drawn parameters (YAML); "" for a person
