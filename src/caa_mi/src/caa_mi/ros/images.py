"""sensor_msgs Image and CameraInfo to and from numpy, without cv_bridge (Debian's is built
against another numpy and OpenCV). Imports no rospy, so a benchmark can use it too."""
import cv2
import numpy as np
from sensor_msgs.msg import CameraInfo, Image


def rgb_image_message(rgb, stamp, frame_id):
    """An rgb8 Image of an (h, w, 3) uint8 array."""
    height, width = rgb.shape[:2]
    msg = Image(height=height, width=width, encoding="rgb8", is_bigendian=0, step=width * 3,
                data=np.ascontiguousarray(rgb).tobytes())
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    return msg


def image_to_rgb(msg):
    """An RGB uint8 array of a sensor_msgs/Image; ValueError for other encodings."""
    channels = {"rgb8": 3, "bgr8": 3, "mono8": 1}.get(msg.encoding)
    if channels is None:
        raise ValueError("image encoding %r is not supported: use rgb8, bgr8 or mono8"
                         % msg.encoding)
    data = np.frombuffer(msg.data, dtype=np.uint8)
    if data.size < msg.step * msg.height:
        raise ValueError("image data is shorter than step x height")
    rows = data[:msg.step * msg.height].reshape(msg.height, msg.step)
    image = rows[:, :msg.width * channels].reshape(msg.height, msg.width, channels)
    if msg.encoding == "bgr8":
        return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    if msg.encoding == "mono8":
        return cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
    return np.ascontiguousarray(image)


def pinhole_camera_info(width, height, focal, stamp, frame_id):
    """The CameraInfo of an ideal pinhole camera: square pixels of focal length ``focal``
    (pixels), principal point at the image centre, no distortion."""
    cx, cy = width / 2.0, height / 2.0
    msg = CameraInfo(width=width, height=height, distortion_model="plumb_bob")
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.D = [0.0] * 5
    msg.K = [focal, 0.0, cx, 0.0, focal, cy, 0.0, 0.0, 1.0]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.P = [focal, 0.0, cx, 0.0, 0.0, focal, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg
