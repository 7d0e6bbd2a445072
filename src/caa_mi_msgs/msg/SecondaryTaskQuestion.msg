# One mental-rotation question of the secondary task: are the two figures of a pair the
# same object, or mirror images of each other? A presenter shows the stimulus; the operator
# answers on secondary_task/answer (caa_mi_msgs/SecondaryTaskAnswer).

uint8 SAME=0
uint8 MIRRORED=1

Header header
uint32 id                 # 1-based within the session
string stimulus_id        # which figure pair to show
float32 rotation          # deg between the two figures
uint8 correct_answer      # SAME or MIRRORED
float32 timeout           # s to answer before the question counts as missed
