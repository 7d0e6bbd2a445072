# Who and what a trial is, published latched once at its start so the bag says it itself.

# The controllers compared (controller), and a baseline session's name in its place.
string CONTROLLER_MI=mi
string CONTROLLER_CAA_MI=caa_mi
string CONTROLLER_BASELINE=baseline
# Who operates (operator).
string OPERATOR_SIMULATED=simulated
string OPERATOR_HUMAN=human

Header header
string participant        # participant id
string controller         # rule base: CONTROLLER_CAA_MI, CONTROLLER_MI or an FLL path; CONTROLLER_BASELINE
uint32 seed               # seed of the schedule (and of the simulated operator)
string operator           # OPERATOR_SIMULATED or OPERATOR_HUMAN
string world              # world file
string[] waypoints        # names of the waypoints to visit, in order
float32 waypoint_radius   # m: within this of a waypoint counts as visited
float32 timeout           # s of sim time after which the trial ends as timed out (0: none)
string schedule_yaml      # the drawn schedule of degradations (YAML)
string participant_yaml   # the simulated operator's drawn parameters (YAML); "" for a person
