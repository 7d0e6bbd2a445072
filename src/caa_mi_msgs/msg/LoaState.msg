# The robot's level of autonomy (LOA), published latched by the mixer on every change.

uint8 STOP=0
uint8 TELEOP=1
uint8 AUTONOMY=2

uint8 INITIATOR_SYSTEM=0
uint8 INITIATOR_OPERATOR=1
uint8 INITIATOR_AI=2

Header header
uint8 level                # STOP, TELEOP or AUTONOMY
uint8 previous_level       # the level before the last switch
uint8 initiator            # who initiated the last switch (INITIATOR_*)
string reason              # why, in words, e.g. "rule 1 fired"
uint32 operator_switches   # switches initiated by the operator since start-up
uint32 ai_switches         # switches initiated by the MI controller since start-up
uint32 system_switches     # switches initiated by the system (start-up, safety)
