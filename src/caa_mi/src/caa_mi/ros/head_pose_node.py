"""Head pose of the operator from camera images.

Subscribes: image (sensor_msgs/Image: rgb8, bgr8 or mono8; remap it to the operator
camera). Publishes: head_pose (caa_mi_msgs/HeadPose) per frame; ~debug_image (rgb8, the
landmarks drawn) only with ~debug_image:=true: by default no image of the operator's face
leaves this node. Parameters: ~device (cpu, or cuda when present), ~executor (auto:
OpenCV's DNN module on the CPU, torch on CUDA; or opencv, or torch), ~tracking (true),
~model_dir (default $CAA_MI_MODEL_DIR or ~/.cache/caa_mi/models), ~debug_image (false).
"""
import threading

import cv2
import rospy
from caa_mi_msgs.msg import HeadPose
from sensor_msgs.msg import Image

from caa_mi.head_pose import HeadPoseEstimator, ModelMissingError
from caa_mi.ros.images import image_to_rgb, rgb_image_message
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, private_param
from caa_mi.tflite_executors import TfliteError


class HeadPoseNode:
    """One estimate per image; frames that arrive while one is being processed are dropped."""

    def __init__(self):
        device = private_param("device", "cpu")
        try:
            self.estimator = HeadPoseEstimator(
                private_param("model_dir", "") or None, device,
                tracking=private_param("tracking", True),
                executor=private_param("executor", "auto"))
        except (ModelMissingError, TfliteError) as error:
            fatal(str(error))
        except ValueError as error:  # an executor unknown, or one that cannot run on device
            fatal("~executor: %s" % error)
        self._busy = threading.Lock()
        self.pub = rospy.Publisher("head_pose", HeadPose, queue_size=10)
        self.debug = private_param("debug_image", False)
        if self.debug:
            self.pub_debug = rospy.Publisher("~debug_image", Image, queue_size=1)
        rospy.Subscriber("image", Image, self._on_image, queue_size=1, buff_size=2 ** 24)
        rospy.loginfo("%s: head pose on %s with %s (%s), waiting for %s", rospy.get_name(),
                      device, self.estimator.executor,
                      "tracking" if self.estimator.tracking else "detecting every frame",
                      rospy.resolve_name("image"))

    def _on_image(self, msg):
        if not self._busy.acquire(blocking=False):
            return
        try:
            try:
                rgb = image_to_rgb(msg)
            except ValueError as error:
                rospy.logwarn_throttle(10.0, "%s: %s" % (rospy.get_name(), error))
                return
            result = self.estimator.process(rgb)
            out = HeadPose(face_found=result.face_found, confidence=result.confidence)
            out.header = msg.header
            if result.face_found:
                out.yaw, out.pitch, out.roll = result.yaw, result.pitch, result.roll
            else:
                out.yaw = out.pitch = out.roll = float("nan")
            self.pub.publish(out)
            if self.debug:
                self._publish_debug(msg, rgb, result)
        finally:
            self._busy.release()

    def _publish_debug(self, msg, rgb, result):
        image = rgb.copy()
        if result.face_found:
            for x, y in result.landmarks[:, :2].astype(int):
                cv2.circle(image, (int(x), int(y)), 1, (0, 255, 0), -1)
            cv2.putText(image, "yaw %.0f" % result.yaw, (10, 30), cv2.FONT_HERSHEY_SIMPLEX,
                        1.0, (255, 255, 0), 2)
        self.pub_debug.publish(rgb_image_message(image, msg.header.stamp, msg.header.frame_id))


def main():
    """Run the head pose node until shutdown."""
    exit_on_help(__doc__)
    init_node("head_pose")
    HeadPoseNode()
    rospy.spin()
