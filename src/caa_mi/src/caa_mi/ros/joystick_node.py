"""A joystick driver for Linux /dev/input/js* (Debian packages no joy).

Publishes: joy (sensor_msgs/Joy) on every change and at ~autorepeat_rate while nothing
changes, so a stick held still is not mistaken for a silent joystick. When the device is
unplugged it stops publishing (teleop then sends zero), and it reopens the device when it
comes back. Parameters: see config/joystick.yaml.
"""
import math
import time

import rospy
from sensor_msgs.msg import Joy

from caa_mi.joystick import JoystickDevice, JoystickParameters
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, read_parameters


class JoystickNode:
    """Reads the device and publishes Joy until shutdown."""

    def __init__(self):
        self.p = read_parameters(JoystickParameters)
        self._pub = rospy.Publisher("joy", Joy, queue_size=10)

    def _publish(self, state):
        msg = Joy(axes=list(state.axes), buttons=list(state.buttons))
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = self.p.frame_id
        self._pub.publish(msg)

    def spin(self):
        """Open, read and reopen the device until ROS shuts down."""
        period = 1.0 / self.p.autorepeat_rate
        device = None
        warned = False
        while not rospy.is_shutdown():
            if device is None:
                try:
                    device = JoystickDevice(self.p.dev)
                except OSError as error:
                    if not warned:
                        rospy.logwarn("%s: cannot open joystick %s (%s); retrying every %.1f s",
                                      rospy.get_name(), self.p.dev, error.strerror,
                                      self.p.retry_period)
                        warned = True
                    time.sleep(self.p.retry_period)
                    continue
                rospy.loginfo("%s: joystick %s opened", rospy.get_name(), self.p.dev)
                warned = False
                last = -math.inf
            try:
                changed = device.read(period)
            except OSError as error:
                rospy.logwarn("%s: joystick %s lost (%s); waiting for it to come back",
                              rospy.get_name(), self.p.dev, error.strerror or error)
                device.close()
                device = None
                warned = True
                time.sleep(self.p.retry_period)
                continue
            now = time.monotonic()
            if changed or now - last >= period:
                self._publish(device.state)
                last = now
        if device is not None:
            device.close()


def main():
    """Run the joystick node until shutdown."""
    exit_on_help(__doc__)
    init_node("joystick")
    JoystickNode().spin()
