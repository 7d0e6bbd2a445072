# One tick of the (CAA-)MI controller.

uint8 STATE_IDLE=0        # the expert has no ACTIVE goal: nothing accumulates
uint8 STATE_WARMUP=1      # building the first average over warmup_ticks ticks, no decision
uint8 STATE_DECIDING=2    # the rule base was evaluated this tick
uint8 STATE_LOCKOUT=3     # after a switch: no decision, nothing accumulates
uint8 STATE_NO_LOA=4      # the LOA is stop or unknown: the AI does not switch
uint8 STATE_DISABLED=5    # ~enabled is false: the AI does not switch

Header header
uint8 state
string rule_base               # rule base evaluated this tick; "" when none was
bool availability_known        # false: no availability, CAA-MI fell back to the MI rules
bool goal_active               # the expert's goal is ACTIVE
float32 v_expert               # expert's commanded linear.x (m/s)
float32 v_cmd                  # robot's commanded linear.x as sent to the base (m/s)
float32 error                  # |v_expert - v_cmd|, clipped (m/s)
float32 error_average          # averaged error, the rule base's error input (m/s)
uint8 ticks_in_average         # ticks accumulated since the last (re)start of the average
float32 speed                  # the rule base's speed input (m/s)
uint8 current_loa              # the rule base's current_loa input
float32 cognitive_availability # the rule base's availability input (deg); NaN when unknown
float32 output                 # change_LOA; NaN when not evaluated or no rule fired
uint8 rule                     # 1-based fired rule in its rule base; 0 for none
bool switch_requested          # the AI asked the mixer to switch LOA this tick
float32 lockout_remaining      # seconds until decisions resume; 0 when not locked out
