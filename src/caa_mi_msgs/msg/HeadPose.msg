# The operator's head pose measured on one camera frame.
# Angles in degrees. yaw: positive when the face turns toward the image's LEFT edge (an
# operator facing an unmirrored webcam turning to their right), negative toward the right
# edge; pitch: positive looking up; roll: positive when the line from the face's right eye
# to its left eye rises in the image. NaN when no face was found.

Header header
bool face_found
float32 yaw
float32 pitch
float32 roll
float32 confidence   # 0..1
