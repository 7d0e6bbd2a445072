# The operator's head pose measured on one camera frame.
# Angles in degrees. yaw: positive when the operator turns to their left (the camera
# sees the face turn to the image's right); pitch: positive looking up; roll: positive
# tilting toward the operator's right shoulder.

Header header
bool face_found
float32 yaw
float32 pitch
float32 roll
float32 confidence   # 0..1
