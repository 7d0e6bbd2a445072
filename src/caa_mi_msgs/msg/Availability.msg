# The operator's cognitive availability, from the filtered head yaw.

uint8 UNKNOWN=0       # no camera frames: the controller falls back to the MI rules
uint8 AVAILABLE=1
uint8 UNAVAILABLE=2

Header header
uint8 state
float32 yaw                      # smoothed signed head yaw (deg)
float32 cognitive_availability   # the controller's input: smoothed |yaw| (deg)
