"""Laser noise injection, as in the original experiment.

Subscribes: scan (sensor_msgs/LaserScan); ~trigger (std_msgs/Empty) starts noise.
Publishes: scan_with_noise (sensor_msgs/LaserScan), ~active (std_msgs/Bool, latched).
Service: ~trigger (std_srvs/Trigger) starts noise for ~noise_period (15 s).
Parameters: see config/laser_noise.yaml; sigma_fraction and noise_period also by
dynamic_reconfigure.
"""
import threading

import rospy
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool
from std_msgs.msg import Empty as EmptyMsg
from std_srvs.srv import Trigger, TriggerResponse

from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, read_parameters
from caa_mi.ros.reconfigure import serve_reconfigure
from caa_mi.ros.topics import publish_from_timer
from caa_mi_sim.cfg import LaserNoiseConfig
from caa_mi_sim.laser_noise import LaserNoise, LaserNoiseParameters


class LaserNoiseNode:
    """Passes scans through, noisy while triggered."""

    def __init__(self):
        p = self.parameters = read_parameters(LaserNoiseParameters)
        self.noise = LaserNoise(p.sigma_fraction, p.noise_period,
                                None if p.seed < 0 else p.seed)
        self._lock = threading.Lock()
        self._was_active = None
        self.pub = rospy.Publisher("scan_with_noise", LaserScan, queue_size=5)
        self.pub_active = rospy.Publisher("~active", Bool, queue_size=1, latch=True)
        rospy.Subscriber("scan", LaserScan, self._on_scan, queue_size=5)
        rospy.Subscriber("~trigger", EmptyMsg, lambda _msg: self._trigger())
        rospy.Service("~trigger", Trigger, lambda _req: TriggerResponse(True, self._trigger()))
        self._report(rospy.get_time())
        self._reconfigure = serve_reconfigure(LaserNoiseConfig, lambda: self.parameters,
                                              self._reconfigured)

    def _reconfigured(self, p):
        with self._lock:
            self.noise.configure(p.sigma_fraction, p.noise_period)
            self.parameters = p

    def _trigger(self):
        now = rospy.get_time()
        with self._lock:
            self.noise.trigger(now)
        message = "laser noise on for %.1f s" % self.noise.noise_period
        rospy.loginfo("%s: %s", rospy.get_name(), message)
        self._report(now)
        return message

    def _report(self, now):
        active = self.noise.active(now)
        if active != self._was_active:
            self._was_active = active
            self.pub_active.publish(Bool(active))

    def _on_scan(self, msg):
        now = msg.header.stamp.to_sec() or rospy.get_time()
        with self._lock:
            if self.noise.active(now):
                msg.ranges = self.noise.apply(msg.ranges, msg.range_min, msg.range_max,
                                              now).astype("float32").tolist()
        self._report(now)
        publish_from_timer(self.pub, msg)


def main():
    """Run the laser noise node until shutdown."""
    exit_on_help(__doc__)
    init_node("laser_noise")
    LaserNoiseNode()
    rospy.spin()
