"""The MI / CAA-MI controller node.

Subscribes: cmd_vel_expert (geometry_msgs/Twist), cmd_vel (geometry_msgs/Twist, what the
mixer sends to the base), expert_move_base/status (actionlib_msgs/GoalStatusArray),
loa_state (caa_mi_msgs/LoaState), availability (caa_mi_msgs/Availability).
Publishes: loa_request (caa_mi_msgs/LoaRequest) when the AI switches,
~diagnostics (caa_mi_msgs/ControllerDiagnostics) every tick; /diagnostics
(diagnostic_msgs/DiagnosticArray, 1 Hz: rule base in use, availability known, expert present,
lockout).
Parameters: see config/controller.yaml; enabled and lockout_duration also by
dynamic_reconfigure (rqt_reconfigure).
"""
import threading

import rospy
from actionlib_msgs.msg import GoalStatusArray
from geometry_msgs.msg import Twist

from caa_mi.cfg import ControllerConfig
from caa_mi.controller import ControllerParameters, build_controller, diagnostics_fields
from caa_mi.diagnostics import controller_report
from caa_mi.fuzzy import CAA_MI_RULE_BASE, MI_RULE_BASE, RuleBaseError
from caa_mi.loa import Initiator, Level
from caa_mi.ros.diagnostics import DiagnosticsPublisher
from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, private_param, read_parameters
from caa_mi.ros.reconfigure import serve_reconfigure
from caa_mi.signals import SamplerTimeouts, TickSampler
from caa_mi_msgs.msg import Availability, ControllerDiagnostics, LoaRequest, LoaState


class ControllerNode:
    """Samples the inputs at the controller's rate and publishes its decisions."""

    def __init__(self):
        parameters = read_parameters(ControllerParameters)
        timeouts = read_parameters(SamplerTimeouts)
        names = (private_param("rule_base", CAA_MI_RULE_BASE),
                 private_param("fallback_rule_base", MI_RULE_BASE))
        calibration = private_param("attention_calibration", "")
        try:
            self.controller, limits = build_controller(*names, calibration, parameters)
        except (RuleBaseError, ValueError) as error:
            fatal(str(error))
        if limits:
            rospy.loginfo("%s: attention thresholds %.1f / %.1f deg from %s", rospy.get_name(),
                          limits["available_max"], limits["unavailable_min"], calibration)
        rule_base, fallback = self.controller.rule_base, self.controller.fallback
        self.sampler = TickSampler(timeouts)
        self._lock = threading.Lock()
        self._pub_request = rospy.Publisher("loa_request", LoaRequest, queue_size=10)
        self._pub_diagnostics = rospy.Publisher("~diagnostics", ControllerDiagnostics,
                                                queue_size=10)
        rospy.Subscriber("cmd_vel_expert", Twist, self._on_twist, self.sampler.v_expert)
        rospy.Subscriber("cmd_vel", Twist, self._on_twist, self.sampler.v_cmd)
        rospy.Subscriber("expert_move_base/status", GoalStatusArray, self._on_status)
        rospy.Subscriber("loa_state", LoaState, self._on_loa)
        rospy.Subscriber("availability", Availability, self._on_availability)
        rospy.loginfo("%s: rule base %s (fallback %s while availability is unknown), %.1f Hz",
                      rospy.get_name(), rule_base.name, fallback.name, parameters.rate)
        self._last = None  # the last tick's (input, result), for the diagnostics
        self._availability_topic = rospy.resolve_name("availability")
        self._lab_diagnostics = DiagnosticsPublisher("caa_mi controller")
        self._timer = rospy.Timer(rospy.Duration(1.0 / parameters.rate), self._tick)
        self._diagnostics_timer = rospy.Timer(rospy.Duration(1.0), self._diagnose)
        self._reconfigure = serve_reconfigure(ControllerConfig,
                                              lambda: self.controller.parameters,
                                              self._reconfigured)

    def _reconfigured(self, parameters):
        with self._lock:
            self.controller.set_parameters(parameters)

    def _on_twist(self, msg, latest):
        with self._lock:
            self.sampler.set_command(latest, msg.linear.x, rospy.get_time())

    def _on_status(self, msg):
        with self._lock:
            self.sampler.set_goal_statuses([s.status for s in msg.status_list], rospy.get_time())

    def _on_loa(self, msg):
        with self._lock:
            self.sampler.loa.set(int(msg.level), rospy.get_time())

    def _on_availability(self, msg):
        with self._lock:
            self.sampler.set_availability(msg.state, msg.cognitive_availability,
                                          rospy.get_time())

    def _tick(self, _event):
        now = rospy.get_time()
        with self._lock:
            inp = self.sampler.sample(now)
            result = self.controller.tick(inp)
            self._last = (inp, result)
            expert_silent = self.sampler.expert_silent(now)
            unknown_because = self.sampler.availability_unknown_reason(
                now, self._availability_topic)
        if inp.loa is None:
            rospy.logwarn_throttle(10.0, "%s: no LOA yet on %s: the AI makes no decision"
                                   % (rospy.get_name(), rospy.resolve_name("loa_state")))
        if expert_silent:
            rospy.logwarn_throttle(10.0, "%s: no status from the expert on %s for %.1f s: the "
                                   "AI makes no decision (start the expert, or remap the topic)"
                                   % (rospy.get_name(),
                                      rospy.resolve_name("expert_move_base/status"),
                                      self.sampler.goal_active.timeout))
        if (result.inputs and not result.availability_known
                and self.controller.rule_base.uses_availability):
            rospy.logwarn_throttle(10.0, "%s: operator availability unknown (%s): evaluating "
                                   "the %s rule base instead"
                                   % (rospy.get_name(), unknown_because, result.rule_base))
        if result.switch:
            reason = "rule %d of %s fired (output %.3f, error average %.4f m/s)" % (
                result.rule, result.rule_base, result.output, result.error_average)
            rospy.loginfo("%s: AI switches %s -> %s: %s", rospy.get_name(),
                          Level(inp.loa).name.lower(), Level(result.target_loa).name.lower(),
                          reason)
            request = LoaRequest(level=result.target_loa, initiator=int(Initiator.AI),
                                 reason=reason)
            request.header.stamp = rospy.Time.from_sec(now)
            self._pub_request.publish(request)
        self._pub_diagnostics.publish(self._diagnostics(inp, result))

    def _diagnose(self, _event):
        now = rospy.get_time()
        with self._lock:
            last = self._last
            rule_base = self.controller.rule_base
            reason = self.sampler.availability_unknown_reason(now, self._availability_topic)
            expert_silent = self.sampler.expert_silent(now)
        in_use = last[1].rule_base if last and last[1].rule_base else rule_base.name
        self._lab_diagnostics.publish([controller_report(
            in_use, rule_base.uses_availability, reason, expert_silent,
            last is not None and last[0].loa is not None,
            last[1].lockout_remaining if last else 0.0)])

    @staticmethod
    def _diagnostics(inp, result):
        msg = ControllerDiagnostics(**diagnostics_fields(inp, result))
        msg.header.stamp = rospy.Time.from_sec(result.t)
        return msg


def main():
    """Run the controller node until shutdown."""
    exit_on_help(__doc__)
    init_node("mi_controller")
    ControllerNode()
    rospy.spin()
