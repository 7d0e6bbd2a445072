# A request to the mixer to change the level of autonomy.
# level: caa_mi_msgs/LoaState STOP, TELEOP or AUTONOMY.
# initiator: caa_mi_msgs/LoaState INITIATOR_OPERATOR, INITIATOR_AI or INITIATOR_SYSTEM.

Header header
uint8 level
uint8 initiator
string reason
