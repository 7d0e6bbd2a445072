"""The operator's camera: a webcam (V4L2 through OpenCV) or a video file.

Publishes: image_raw (sensor_msgs/Image, rgb8), camera_info (sensor_msgs/CameraInfo, an
approximate pinhole from ~fov), ~connected (std_msgs/Bool, latched). When the device is
unplugged it reports the camera as down and keeps retrying with exponential backoff; a
video file that ends stops the node unless ~loop. Parameters: see config/camera.yaml.
These are images of the operator's face: only the head pose node should subscribe, and
the recording launch file leaves them out.
"""
import math
import time

import rospy
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Bool

from caa_mi.camera import Camera, CameraParameters, backoff
from caa_mi.ros.images import pinhole_camera_info, rgb_image_message
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, read_parameters


def main():
    """Publish frames until shutdown."""
    exit_on_help(__doc__)
    init_node("operator_camera")
    try:
        p = read_parameters(CameraParameters)
    except ValueError as error:
        fatal(str(error))
    camera = Camera(p)
    pub_image = rospy.Publisher("image_raw", Image, queue_size=2)
    pub_info = rospy.Publisher("camera_info", CameraInfo, queue_size=2)
    pub_up = rospy.Publisher("~connected", Bool, queue_size=1, latch=True)
    pub_up.publish(Bool(False))
    attempt, up = 0, False
    period = 1.0 / p.fps
    next_frame = time.monotonic()
    while not rospy.is_shutdown():
        if not up:
            if camera.open():
                rospy.loginfo("%s: camera %s open", rospy.get_name(), p.device)
                up, attempt = True, 0
                pub_up.publish(Bool(True))
            else:
                wait = backoff(attempt, p.retry_min, p.retry_max)
                rospy.logwarn("%s: camera %s is down; retrying in %.1f s", rospy.get_name(),
                              p.device, wait)
                attempt += 1
                time.sleep(wait)
                continue
        frame = camera.read()
        if frame is None:
            camera.close()
            up = False
            pub_up.publish(Bool(False))
            if p.is_file and not p.loop:
                rospy.loginfo("%s: end of %s", rospy.get_name(), p.device)
                break
            rospy.logwarn("%s: camera %s stopped delivering frames", rospy.get_name(),
                          p.device)
            continue
        stamp = rospy.Time.now()
        h, w = frame.shape[:2]
        pub_image.publish(rgb_image_message(frame, stamp, p.frame_id))
        focal = (w / 2.0) / math.tan(math.radians(p.fov) / 2.0)  # ~fov is horizontal
        pub_info.publish(pinhole_camera_info(w, h, focal, stamp, p.frame_id))
        if p.is_file:  # pace a file; a device paces itself
            next_frame += period
            time.sleep(max(0.0, next_frame - time.monotonic()))
    camera.close()
