# operator_camera: the webcam facing the operator.
device: "0"                 # V4L2 index, /dev/videoN, or a video file
width: 640
height: 480
fps: 30.0
loop: false                 # restart a video file at its end
retry_min: 0.5              # s before the first reopen of a lost device, doubling...
retry_max: 8.0              # ...up to this
fov: 60.0                   # deg, horizontal, for the approximate CameraInfo
frame_id: operator_camera
