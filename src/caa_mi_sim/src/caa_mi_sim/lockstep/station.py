"""The operator's side of the lockstep trial, each node as its ROS node drives its core: the
simulated operator (caa_mi_sim.operator_station), teleop (caa_mi.teleop), the availability
filter (caa_mi.availability), the MI / CAA-MI controller (caa_mi.controller with
caa_mi.signals' TickSampler) and the mixer (caa_mi.mixer)."""
import math

from actionlib_msgs.msg import GoalID, GoalStatusArray
from caa_mi_msgs.msg import (Availability, ControllerDiagnostics, HeadPose, LoaRequest, LoaState,
                             SecondaryTaskAnswer, SecondaryTaskQuestion, TrialInfo, TrialStatus)
from geometry_msgs.msg import PoseArray, PoseStamped, Twist
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import Joy, LaserScan
from std_msgs.msg import Bool

from caa_mi.availability import (AvailabilityFilter, AvailabilityParameters, AvailabilityState,
                                 load_calibration)
from caa_mi.controller import ControllerParameters, build_controller, diagnostics_fields
from caa_mi.fuzzy import CAA_MI_RULE_BASE, MI_RULE_BASE
from caa_mi.loa import Initiator, Level
from caa_mi.mixer import Mixer, MixerParameters, finite_command
from caa_mi.signals import SamplerTimeouts, TickSampler
from caa_mi.teleop import JoyTeleop, TeleopParameters
from caa_mi_sim.lockstep.launch import Node
from caa_mi_sim.lockstep.transforms import TransformListener
from caa_mi_sim.operator_model import Observation, Question
from caa_mi_sim.operator_station import (Joystick, SimulatedOperatorParameters, head_pose_fields,
                                         load_profile, make_operator, observe_goal_status,
                                         observe_scan)
from caa_mi_sim.ros.convert import yaw_quaternion


class SimulatedOperatorNode(Node):
    """simulated_operator: the model fed what the display shows; Joy and the head pose at
    their rates, goal clicks and answers when it acts."""

    def __init__(self, *args):
        super().__init__("simulated_operator", *args)
        self.p = self.parameters(SimulatedOperatorParameters)
        self.mapping = self.parameters(TeleopParameters)
        self.profile = load_profile(self.p)
        self.model = None
        self._obs = Observation(t=0.0, started=False)
        self._info = self._waypoint_poses = None
        self.tf = TransformListener(self.bus, self.names)
        self.joystick = Joystick(self.mapping)
        self._joy = Joy(axes=self.joystick.axes, buttons=self.joystick.buttons)
        self.subscribe("trial/info", TrialInfo, self._on_info)
        self.subscribe("trial/status", TrialStatus,
                       lambda m: setattr(self._obs, "started", not m.done))
        self.subscribe("waypoints", PoseArray, self._on_waypoints)
        self.subscribe("odom", Odometry,
                       lambda m: setattr(self._obs, "speed", abs(m.twist.twist.linear.x)))
        self.subscribe("loa_state", LoaState, lambda m: setattr(
            self._obs, "level", Level(m.level) if m.level in (0, 1, 2) else None))
        self.subscribe("move_base/plan", Path, lambda m: setattr(
            self._obs, "plan", [(q.pose.position.x, q.pose.position.y) for q in m.poses]))
        self.subscribe("move_base/status", GoalStatusArray,
                       lambda m: observe_goal_status(self._obs, m))
        self.subscribe("scan", LaserScan, lambda m: observe_scan(self._obs, m, self.p.front_sector))
        self.subscribe("secondary_task/question", SecondaryTaskQuestion, lambda m: setattr(
            self._obs, "question", Question(m.id, m.correct_answer, m.rotation) if m.id else None))
        self.subscribe("secondary_task/active", Bool,
                       lambda m: setattr(self._obs, "secondary_active", bool(m.data)))
        self.timer(self.p.joy_rate, self._tick)
        self.timer(self.p.head_pose_rate, self._head)

    def _on_info(self, msg):
        self._info = msg
        self._make_model()

    def _on_waypoints(self, msg):
        self._waypoint_poses = [(q.position.x, q.position.y) for q in msg.poses]
        self._make_model()

    def _make_model(self):
        if self.model is None and self._info is not None:
            self.model = make_operator(self.profile, self._info.waypoints, self._waypoint_poses,
                                       self._info.waypoint_radius, self.mapping, self.p.seed,
                                       self.names("waypoints"))

    def _pose(self):
        try:
            return self.tf.lookup(self.p.map_frame, self.p.base_frame)
        except LookupError:
            return None

    def _tick(self):
        if self.model is None:
            return
        now = self.now()
        self._obs.t = now
        self._obs.pose = self._pose()
        action = self.model.step(self._obs)
        pressed = self.joystick.apply(action, now)
        if pressed is not None:
            self.log("INFO", "presses %s", pressed.name.lower())
        self._joy.header.stamp = self.stamp()
        self.publish("joy", self._joy)
        if action.goal is not None:
            goal = PoseStamped()
            goal.header.stamp = self.stamp()
            goal.header.frame_id = self.p.map_frame
            goal.pose.position.x, goal.pose.position.y = action.goal[0], action.goal[1]
            goal.pose.orientation = yaw_quaternion(action.goal[2])
            self.publish("move_base_simple/goal", goal)
            self.log("INFO", "clicks goal (%.2f, %.2f)", *action.goal[:2])
        if action.answer is not None:
            answer = SecondaryTaskAnswer(question_id=action.answer[0], answer=action.answer[1])
            answer.header.stamp = self.stamp()
            self.publish("secondary_task/answer", answer)

    def _head(self):
        if self.model is None:
            return
        msg = HeadPose(**head_pose_fields(*self.model.head_pose(self.now())))
        msg.header.stamp = self.stamp()
        self.publish("head_pose", msg)


class TeleopNode(Node):
    """teleop: Joy in; cmd_vel_teleop at its rate and LOA requests from the buttons out."""

    def __init__(self, *args):
        super().__init__("teleop", *args)
        parameters = self.parameters(TeleopParameters)
        if parameters.heartbeat_rate > 0:
            raise ValueError("/teleop: parameter ~heartbeat_rate = %g: the operator station's "
                             "heartbeat runs on the wall clock, which a lockstep trial does not "
                             "read; set it to 0" % parameters.heartbeat_rate)
        self.teleop = JoyTeleop(parameters)
        self._reported = set()
        self.subscribe("joy", Joy, self._on_joy)
        self.timer(parameters.rate, self._publish)

    def _on_joy(self, msg):
        levels = self.teleop.on_joy(msg.axes, msg.buttons, self.now())
        for problem in self.teleop.problems:
            if problem not in self._reported:
                self._reported.add(problem)
                self.log("WARN", "%s", problem)
        for level in levels:
            request = LoaRequest(level=int(level), initiator=int(Initiator.OPERATOR),
                                 reason="joystick button")
            request.header.stamp = self.stamp()
            self.publish("loa_request", request)

    def _publish(self):
        command = self.teleop.command(self.now())
        if command is None:
            return
        twist = Twist()
        twist.linear.x, twist.angular.z = command
        self.publish("cmd_vel_teleop", twist)


class AvailabilityNode(Node):
    """availability: the head pose in, the operator's availability out at its rate."""

    def __init__(self, *args):
        super().__init__("availability", *args)
        calibration = self.param("attention_calibration", "")
        overrides = load_calibration(calibration) if calibration else {}
        parameters = self.parameters(AvailabilityParameters, **overrides)
        self.filter = AvailabilityFilter(parameters)
        self._state = None
        self.subscribe("head_pose", HeadPose, lambda m: self.filter.update(
            m.header.stamp.to_sec() or self.now(), m.face_found, m.yaw))
        self.timer(parameters.rate, self._publish)

    def _publish(self):
        estimate = self.filter.estimate(self.now())
        if estimate.state != self._state:
            self.log("INFO", "operator %s", AvailabilityState(estimate.state).name.lower())
            self._state = estimate.state
        msg = Availability(state=estimate.state,
                           yaw=estimate.yaw if math.isfinite(estimate.yaw) else math.nan,
                           cognitive_availability=estimate.cognitive_availability)
        msg.header.stamp = self.stamp()
        self.publish("availability", msg)


class ControllerNode(Node):
    """mi_controller: samples its inputs at the controller's rate, ticks the controller,
    and publishes its diagnostics and the AI's LOA requests."""

    def __init__(self, *args):
        super().__init__("mi_controller", *args)
        parameters = self.parameters(ControllerParameters)
        self.controller, _ = build_controller(
            self.param("rule_base", CAA_MI_RULE_BASE),
            self.param("fallback_rule_base", MI_RULE_BASE),
            self.param("attention_calibration", ""), parameters)
        self.sampler = s = TickSampler(self.parameters(SamplerTimeouts))
        self.subscribe("cmd_vel_expert", Twist,
                       lambda m: s.set_command(s.v_expert, m.linear.x, self.now()))
        self.subscribe("cmd_vel", Twist, lambda m: s.set_command(s.v_cmd, m.linear.x, self.now()))
        self.subscribe("expert_move_base/status", GoalStatusArray, lambda m: s.set_goal_statuses(
            [g.status for g in m.status_list], self.now()))
        self.subscribe("loa_state", LoaState, lambda m: s.loa.set(int(m.level), self.now()))
        self.subscribe("availability", Availability, lambda m: s.set_availability(
            m.state, m.cognitive_availability, self.now()))
        self.timer(parameters.rate, self._tick)

    def _tick(self):
        inp = self.sampler.sample(self.now())
        result = self.controller.tick(inp)
        if result.switch:
            reason = "rule %d of %s fired (output %.3f, error average %.4f m/s)" % (
                result.rule, result.rule_base, result.output, result.error_average)
            self.log("INFO", "AI switches %s -> %s: %s", Level(inp.loa).name.lower(),
                     Level(result.target_loa).name.lower(), reason)
            request = LoaRequest(level=result.target_loa, initiator=int(Initiator.AI),
                                 reason=reason)
            request.header.stamp = self.stamp()
            self.publish("loa_request", request)
        msg = ControllerDiagnostics(**diagnostics_fields(inp, result))
        msg.header.stamp = self.stamp()
        self.publish("~diagnostics", msg)


class MixerNode(Node):
    """mixer: forwards the active level's command to the base, publishes the LOA (latched),
    zero while the active source is silent, and cancels the goals on stop."""

    def __init__(self, *args):
        super().__init__("mixer", *args)
        p = self.parameters(MixerParameters)
        if p.heartbeat_timeout > 0:
            raise ValueError("/mixer: parameter ~heartbeat_timeout = %g: the operator "
                             "station's heartbeat runs on the wall clock, which a lockstep "
                             "trial does not read; set it to 0" % p.heartbeat_timeout)
        self.cancel_topics = list(self.param("cancel_topics", ["move_base/cancel"]))
        self.mixer = Mixer.from_parameters(p, heartbeat_clock=self.now)
        self.subscribe("cmd_vel_teleop", Twist, lambda m: self._on_command(m, "teleop"))
        self.subscribe("cmd_vel_nav", Twist, lambda m: self._on_command(m, "navigation"))
        self.subscribe("loa_request", LoaRequest, self._on_request)
        self._publish_state()
        self.log("INFO", "starting in %s", self.mixer.level.name.lower())
        self.timer(p.rate, self._watchdog)

    def _on_command(self, msg, source):
        if not finite_command((msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x,
                               msg.angular.y, msg.angular.z)):
            self.log("WARN", "%s command with NaN or inf ignored: sending zero", source)
            msg = None
        moving = msg is not None and (msg.linear.x != 0.0 or msg.angular.z != 0.0)
        change = self.mixer.override(moving) if source == "teleop" else None
        forward = self.mixer.on_command(source, msg, self.now())
        if change is not None:
            self._announce(change)
        if forward is not None:
            self.publish("cmd_vel", forward)

    def _on_request(self, msg):
        try:
            level, initiator = Level(msg.level), Initiator(msg.initiator)
        except ValueError:
            self.log("WARN", "ignoring LOA request with level %d, initiator %d", msg.level,
                     msg.initiator)
            return
        change = self.mixer.request(level, initiator, msg.reason)
        if change is not None:
            self._announce(change)

    def _announce(self, change):
        self.publish("cmd_vel", Twist())
        self.log("INFO", "%s -> %s by %s%s", change.previous.name.lower(),
                 change.level.name.lower(), change.initiator.name.lower(),
                 ": " + change.reason if change.reason else "")
        if change.level == Level.STOP:
            for topic in self.cancel_topics:
                self.publish(topic, GoalID())
        self._publish_state()

    def _publish_state(self):
        msg = LoaState(**self.mixer.state_fields())
        msg.header.stamp = self.stamp()
        self.publish("loa_state", msg, latch=True)

    def _watchdog(self):
        if self.mixer.zero_due(self.now()):
            self.publish("cmd_vel", Twist())
