"""The joystick teleoperation node.

Subscribes: joy (sensor_msgs/Joy). Publishes: cmd_vel_teleop (geometry_msgs/Twist) at
~rate while the joystick speaks, zero a few times when it falls silent, then nothing until
it speaks again (nothing at all before it first speaks); loa_request (caa_mi_msgs/LoaRequest) when an LOA
button is pressed; with ~heartbeat_rate > 0, operator_heartbeat (std_msgs/Empty) at that
rate in wall time, for a mixer on the robot that stops the base when this station falls
silent.
Parameters: see config/teleop.yaml.
"""
import threading
import time

import rospy
from caa_mi_msgs.msg import LoaRequest
from geometry_msgs.msg import Twist
from sensor_msgs.msg import Joy
from std_msgs.msg import Empty

from caa_mi.loa import Initiator
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, read_parameters
from caa_mi.ros.topics import publish_from_timer
from caa_mi.teleop import JoyTeleop, TeleopParameters


class TeleopNode:
    """Joy in, velocity and LOA requests out."""

    def __init__(self):
        parameters = read_parameters(TeleopParameters)
        self.teleop = JoyTeleop(parameters)
        self._lock = threading.Lock()
        self._reported = set()
        self._pub_cmd = rospy.Publisher("cmd_vel_teleop", Twist, queue_size=10)
        self._pub_request = rospy.Publisher("loa_request", LoaRequest, queue_size=10)
        rospy.Subscriber("joy", Joy, self._on_joy)
        self._timer = rospy.Timer(rospy.Duration(1.0 / parameters.rate), self._publish)
        if parameters.heartbeat_rate > 0:
            # Wall time, as the mixer times it: a paused or slow simulation's clock must
            # not make a live station look silent.
            threading.Thread(target=self._beat, args=(1.0 / parameters.heartbeat_rate,),
                             name="heartbeat", daemon=True).start()
        rospy.on_shutdown(self.stop)

    def _on_joy(self, msg):
        with self._lock:
            levels = self.teleop.on_joy(msg.axes, msg.buttons, rospy.get_time())
            problems = [p for p in self.teleop.problems if p not in self._reported]
            self._reported.update(problems)
        for problem in problems:
            rospy.logwarn("%s: %s", rospy.get_name(), problem)
        for level in levels:
            request = LoaRequest(level=int(level), initiator=int(Initiator.OPERATOR),
                                 reason="joystick button")
            request.header.stamp = rospy.Time.now()
            self._pub_request.publish(request)

    def _publish(self, _event):
        with self._lock:
            command = self.teleop.command(rospy.get_time())
        if command is None or rospy.is_shutdown():
            return
        twist = Twist()
        twist.linear.x, twist.angular.z = command
        self._pub_cmd.publish(twist)

    @staticmethod
    def _beat(period):
        heartbeat = rospy.Publisher("operator_heartbeat", Empty, queue_size=1)
        while not rospy.is_shutdown():
            publish_from_timer(heartbeat, Empty())
            time.sleep(period)

    def stop(self):
        """Send a last zero command on shutdown, before rospy closes the publisher."""
        self._timer.shutdown()
        try:
            self._pub_cmd.publish(Twist())
        except rospy.ROSException:  # already closed: nothing can be sent any more
            pass


def main():
    """Run the teleop node until shutdown."""
    exit_on_help(__doc__)
    init_node("teleop")
    TeleopNode()
    rospy.spin()
