"""The command mixer node.

Subscribes: cmd_vel_teleop and cmd_vel_nav (geometry_msgs/Twist), loa_request
(caa_mi_msgs/LoaRequest), e_stop (std_msgs/Bool: true forces zero, as a twist_mux lock),
operator_heartbeat (std_msgs/Empty, from an operator station on another machine; with
~heartbeat_timeout > 0 its silence forces zero). Publishes: cmd_vel (geometry_msgs/Twist) to the base, loa_state
(caa_mi_msgs/LoaState, latched), and an empty actionlib_msgs/GoalID on each of
~cancel_topics when the level becomes stop, which cancels every goal of a move_base;
/diagnostics (diagnostic_msgs/DiagnosticArray, 1 Hz: level, sources fresh, e-stop).
While the ROS master is lost (noticed within a second) it commands zero at ~rate, whatever
the sources say, until the master answers again and the mixer is registered with it.
Parameters: see config/mixer.yaml; teleop_timeout, navigation_timeout and lock_timeout
also by dynamic_reconfigure (rqt_reconfigure).
"""
import threading
import time

import rospy
from actionlib_msgs.msg import GoalID
from caa_mi_msgs.msg import LoaRequest, LoaState
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, Empty

from caa_mi.diagnostics import mixer_report
from caa_mi.loa import Initiator, Level
from caa_mi.mixer import Mixer, MixerParameters, finite_command
from caa_mi.ros.diagnostics import DiagnosticsPublisher
from caa_mi.ros.master_watch import SAFETY_POLL_PERIOD, init_node
from caa_mi.cfg import MixerConfig
from caa_mi.ros.params import exit_on_help, fatal, private_param, read_parameters
from caa_mi.ros.reconfigure import serve_reconfigure


class MixerNode:
    """Forwards the active source to the base and publishes the LOA."""

    def __init__(self, master_watch):
        p = read_parameters(MixerParameters)
        cancel_topics = private_param("cancel_topics", ["move_base/cancel"])
        if not isinstance(cancel_topics, list):
            fatal("parameter ~cancel_topics = %r: expected a list of topic names" % cancel_topics)
        try:
            self.mixer = Mixer.from_parameters(p)
        except ValueError as error:
            fatal(str(error))
        self.parameters = p
        self._lock = threading.Lock()
        self._pub_cmd = rospy.Publisher("cmd_vel", Twist, queue_size=10)
        self._pub_state = rospy.Publisher("loa_state", LoaState, queue_size=1, latch=True)
        self._pub_cancel = [rospy.Publisher(t, GoalID, queue_size=1, latch=False)
                            for t in cancel_topics]
        rospy.Subscriber("cmd_vel_teleop", Twist, self._on_command, "teleop")
        rospy.Subscriber("cmd_vel_nav", Twist, self._on_command, "navigation")
        rospy.Subscriber("loa_request", LoaRequest, self._on_request)
        rospy.Subscriber("e_stop", Bool, self._on_lock)
        self._station_silent = p.heartbeat_timeout > 0  # logged once heard
        if p.heartbeat_timeout > 0:
            rospy.Subscriber("operator_heartbeat", Empty, self._on_heartbeat)
            rospy.loginfo("%s: zero velocity until the operator station's heartbeat on %s "
                          "is heard", rospy.get_name(), rospy.resolve_name("operator_heartbeat"))
            threading.Thread(target=self._guard_station, args=(1.0 / p.rate,),
                             name="station_guard", daemon=True).start()
        self._publish_state()
        rospy.loginfo("%s: starting in %s", rospy.get_name(), self.mixer.level.name.lower())
        self._timer = rospy.Timer(rospy.Duration(1.0 / p.rate), self._watchdog)
        self._diagnostics = DiagnosticsPublisher("caa_mi mixer")
        self._diagnostics_timer = rospy.Timer(rospy.Duration(1.0), self._diagnose)
        rospy.on_shutdown(self._stop_base)
        master_watch.on_lost.append(self._on_master_lost)
        master_watch.on_back.append(self._on_master_back)
        with self._lock:  # a loss between the watch's start and now has no callback
            self.mixer.master_lost = master_watch.lost
        self._reconfigure = serve_reconfigure(MixerConfig, lambda: self.parameters,
                                              self._reconfigured)

    def _reconfigured(self, p):
        with self._lock:
            self.mixer.set_timeouts(p.teleop_timeout, p.navigation_timeout, p.lock_timeout)
            self.parameters = p

    def _on_command(self, msg, source):
        if not finite_command((msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x,
                               msg.angular.y, msg.angular.z)):
            rospy.logwarn_throttle(5.0, "%s: %s command with NaN or inf ignored: sending zero"
                                   % (rospy.get_name(), source))
            msg = None
        moving = msg is not None and (msg.linear.x != 0.0 or msg.angular.z != 0.0)
        with self._lock:
            change = self.mixer.override(moving) if source == "teleop" else None
            forward = self.mixer.on_command(source, msg, rospy.get_time())
        if change is not None:
            self._announce(change)
        if forward is not None:
            self._pub_cmd.publish(forward)

    def _on_lock(self, msg):
        with self._lock:
            was = self.mixer.locked(rospy.get_time())
            self.mixer.set_lock(msg.data, rospy.get_time())
            now_locked = self.mixer.locked(rospy.get_time())
        if now_locked and not was:
            self._pub_cmd.publish(Twist())
            rospy.logwarn("%s: e-stop engaged on %s: zero velocity until it is released",
                          rospy.get_name(), rospy.resolve_name("e_stop"))
        elif was and not now_locked:
            rospy.loginfo("%s: e-stop released", rospy.get_name())

    def _on_heartbeat(self, _msg):
        with self._lock:
            self.mixer.beat()

    def _on_master_lost(self):
        with self._lock:
            self.mixer.master_lost = True
        self._pub_cmd.publish(Twist())
        rospy.logerr("%s: no ROS master: zero velocity until it is back", rospy.get_name())

    def _on_master_back(self):
        with self._lock:
            self.mixer.master_lost = False
        rospy.logwarn("%s: ROS master back: forwarding %s again", rospy.get_name(),
                      self.mixer.level.name.lower())

    def _on_request(self, msg):
        try:
            level, initiator = Level(msg.level), Initiator(msg.initiator)
        except ValueError:
            rospy.logwarn("%s: ignoring LOA request with level %d, initiator %d: level must be "
                          "0-2 and initiator 0-2", rospy.get_name(), msg.level, msg.initiator)
            return
        with self._lock:
            change = self.mixer.request(level, initiator, msg.reason)
        if change is not None:
            self._announce(change)

    def _announce(self, change):
        """Zero, log and publish a change of level (and cancel the goals on stop)."""
        self._pub_cmd.publish(Twist())
        rospy.loginfo("%s: %s -> %s by %s%s", rospy.get_name(), change.previous.name.lower(),
                      change.level.name.lower(), change.initiator.name.lower(),
                      ": " + change.reason if change.reason else "")
        if change.level == Level.STOP:
            for pub in self._pub_cancel:
                pub.publish(GoalID())
        self._publish_state()

    def _publish_state(self):
        msg = LoaState(**self.mixer.state_fields())
        msg.header.stamp = rospy.Time.now()
        self._pub_state.publish(msg)

    def _watchdog(self, _event):
        with self._lock:
            due = self.mixer.zero_due(rospy.get_time())
        if due:
            self._pub_cmd.publish(Twist())

    def _guard_station(self, period):
        """Zero at ``period`` in wall time while the operator station is silent: a lost link
        is a real-time event, and the ROS clock (a simulation's) may stall with it."""
        while not rospy.is_shutdown():
            time.sleep(period)
            with self._lock:
                silent = self.mixer.station_silent()
            if silent:
                self._pub_cmd.publish(Twist())
            if silent != self._station_silent:
                self._station_silent = silent
                if silent:
                    rospy.logerr("%s: the operator station's heartbeat is silent: zero "
                                 "velocity until it is back", rospy.get_name())
                else:
                    rospy.loginfo("%s: operator station heard: forwarding %s",
                                  rospy.get_name(), self.mixer.level.name.lower())

    def _diagnose(self, _event):
        now = rospy.get_time()
        with self._lock:
            reports = [mixer_report(self.mixer.level.name.lower(),
                                    self.mixer.fresh_sources(now), self.mixer.locked(now),
                                    self.mixer.station_silent())]
        self._diagnostics.publish(reports)

    def _stop_base(self):
        self._pub_cmd.publish(Twist())


def main():
    """Run the mixer node until shutdown."""
    exit_on_help(__doc__)
    MixerNode(init_node("mixer", watch_period=SAFETY_POLL_PERIOD))
    rospy.spin()
