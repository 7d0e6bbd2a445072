"""The operator's cognitive availability from the head pose.

Subscribes: head_pose (caa_mi_msgs/HeadPose). Publishes: availability
(caa_mi_msgs/Availability) at ~rate: state AVAILABLE / UNAVAILABLE / UNKNOWN, smoothed signed
yaw and the controller's input (smoothed |yaw|, or unavailable_value when no face is seen);
/diagnostics (diagnostic_msgs/DiagnosticArray, 1 Hz: camera frames arriving, face found).
Parameters: see config/availability.yaml; ~attention_calibration (a calibrate_attention
YAML) sets yaw_offset, available_max and unavailable_min, which dynamic_reconfigure
(rqt_reconfigure) also changes during a session.
"""
import math
import threading

import rospy
from caa_mi_msgs.msg import Availability, HeadPose

from caa_mi.availability import (AvailabilityFilter, AvailabilityParameters,
                                 AvailabilityState, load_calibration)
from caa_mi.diagnostics import availability_report
from caa_mi.cfg import AvailabilityConfig
from caa_mi.ros.diagnostics import DiagnosticsPublisher
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, private_param, read_parameters
from caa_mi.ros.reconfigure import serve_reconfigure
from caa_mi.ros.topics import publish_from_timer



class AvailabilityNode:
    """Filters head yaw and publishes availability at a fixed rate."""

    def __init__(self):
        calibration = private_param("attention_calibration", "")
        try:
            overrides = load_calibration(calibration) if calibration else {}
            parameters = read_parameters(AvailabilityParameters, **overrides)
        except ValueError as error:
            fatal(str(error))
        self.filter = AvailabilityFilter(parameters)
        self._lock = threading.Lock()
        self._state = None
        self.pub = rospy.Publisher("availability", Availability, queue_size=10)
        rospy.Subscriber("head_pose", HeadPose, self._on_pose, queue_size=10)
        self._timer = rospy.Timer(rospy.Duration(1.0 / parameters.rate), self._publish)
        self._diagnostics = DiagnosticsPublisher("caa_mi availability")
        self._diagnostics_timer = rospy.Timer(rospy.Duration(1.0), self._diagnose)
        self._reconfigure = serve_reconfigure(AvailabilityConfig, lambda: self.filter.p,
                                              self._reconfigured)

    def _reconfigured(self, parameters):
        with self._lock:
            self.filter.set_parameters(parameters)

    def _on_pose(self, msg):
        stamp = msg.header.stamp.to_sec() or rospy.get_time()
        with self._lock:
            self.filter.update(stamp, msg.face_found, msg.yaw)

    def _publish(self, _event):
        now = rospy.get_time()
        with self._lock:
            estimate = self.filter.estimate(now)
        if estimate.state != self._state:
            rospy.loginfo("%s: operator %s", rospy.get_name(),
                          AvailabilityState(estimate.state).name.lower())
            self._state = estimate.state
        msg = Availability(state=estimate.state,
                           yaw=estimate.yaw if math.isfinite(estimate.yaw) else float("nan"),
                           cognitive_availability=estimate.cognitive_availability)
        msg.header.stamp = rospy.Time.from_sec(now)
        publish_from_timer(self.pub, msg)

    def _diagnose(self, _event):
        now = rospy.get_time()
        with self._lock:
            state = AvailabilityState(self.filter.estimate(now).state).name.lower()
            frames, face = self.filter.inputs(now)
        self._diagnostics.publish([availability_report(state, frames, face)])


def main():
    """Run the availability node until shutdown."""
    exit_on_help(__doc__)
    init_node("availability")
    AvailabilityNode()
    rospy.spin()
