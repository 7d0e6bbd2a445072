"""A simulated operator at the operator control unit (OCU), for exercising controllers.

It is a model for running and comparing MI and CAA-MI, not a claim about people. It acts
only through what a person at the OCU has: the joystick (axes and LOA buttons), goal
clicks on the map, its head (the yaw a webcam would see) and the secondary task's answer
keys. It sees only what the display shows: the robot's pose on the map, the LOA, the
robot's plan, the goal's status, the robot's speed and the laser's view of nearby
obstacles, and the secondary task's current question.

Behaviour, as the paper instructed its participants:

* Primary task: visit the waypoints in order; at each, stop and count the boxes (for
  ``count_time``), then click the next waypoint as the goal. Each leg is driven in
  autonomy with probability ``autonomy_preference``, else in teleop (the operator presses
  the button for the leg's level if the robot is not in it). In teleop it follows the plan
  the display draws (pure pursuit with noise on the stick, slowing for turns, the goal
  and obstacles close ahead, backing off when one is too close, never turning into a side
  that is right there); driving for 4 ``stall_patience`` without getting a metre closer, it
  lets the robot try in autonomy. In autonomy it watches; each ``stall_patience`` of a
  visible stall it takes over in teleop with probability ``takeover_probability``.
  A goal the display shows as aborted is clicked again.
* Secondary task, which has priority: when it starts, the operator hands the robot over
  to autonomy first with probability ``handover_probability`` (if it is in teleop), then
  turns to the secondary screen; it answers each question after a drawn response time
  (only time spent looking at the secondary screen counts) whose median rises linearly with
  the pair's rotation, as in Shepard and Metzler's data (``answer_base_time`` plus the angle
  over ``rotation_rate``), right with a probability that falls linearly with the angle
  (``accuracy`` at 0 degrees, less ``accuracy_loss`` per 180, never below chance: see
  :func:`median_response_time` and :func:`answer_accuracy`); after an answer it glances
  back at the main screen with probability
  ``glance_probability``. An LOA change pulls its attention back with probability
  ``attention_pull`` (the display changes colour); seeing teleop while the secondary task
  runs, it hands back to autonomy with probability ``handover_probability``. Its hands
  leave the joystick while it looks at the secondary screen.
* Head: near its straight-ahead yaw (with a slow wander) while on the main screen, at
  ``secondary_yaw`` degrees to one side while on the secondary screen; the head turns with
  a first-order lag, the measurement has noise, and the face is lost to the camera beyond
  ``dropout_yaw`` and in occasional short dropouts.

Every parameter (caa_mi_sim.operator_profile) is drawn per participant from population
ranges (config/operator_population.yaml); reaction times delay every decision. Times are
the simulation's.
"""
import enum
import math
import random
from dataclasses import dataclass
from typing import List, Optional, Tuple

from caa_mi.loa import Level
from caa_mi.signals import GOAL_STATUS_ABORTED, GOAL_STATUS_ACTIVE
from caa_mi_experiment.secondary_task import MIRRORED, SAME
from caa_mi_sim.operator_profile import check_profile

BACK_OFF = 0.25        # fraction of full stick backwards when an obstacle is too close ahead
DRIVE_PATIENCE_FACTOR = 4  # teleop without a metre of progress for this x stall_patience: autonomy


class Phase(enum.Enum):
    """Where the operator is in the primary task."""

    WAITING = "waiting"    # for the start; a secondary-task-only session stays here
    LEG = "leg"            # on the way to the next waypoint
    COUNTING = "counting"  # at a waypoint, counting its boxes
    DONE = "done"          # every waypoint visited


class ActionKind(enum.Enum):
    """What a decision does once the operator's reaction time has passed."""

    BUTTON = "button"                      # press the LOA button of the payload's level
    GOAL = "goal"                          # click the payload (x, y, yaw) as the goal
    ATTEND_SECONDARY = "attend_secondary"  # turn to the secondary screen


@dataclass
class Question:
    """The secondary task's current question, as the presenter shows it."""

    id: int
    correct_answer: int
    rotation: float = 0.0  # deg between the pair's two figures


@dataclass
class Observation:
    """What the operator can see at one instant."""

    t: float
    started: bool                          # the experimenter said go
    pose: Optional[Tuple[float, float, float]] = None  # x, y, yaw on the map
    speed: float = 0.0                     # m/s, the robot's
    level: Optional[int] = None            # the LOA shown
    plan: Optional[List[Tuple[float, float]]] = None
    goal_status: Optional[int] = None      # actionlib status of the newest goal
    front_clearance: float = math.inf      # m to the nearest obstacle ahead
    left_clearance: float = math.inf       # m to the nearest obstacle ahead on the left
    right_clearance: float = math.inf      # ... and on the right
    question: Optional[Question] = None
    secondary_active: bool = False


@dataclass
class Action:
    """What the operator does at one instant. Axes are raw stick values in [-1, 1]."""

    linear_axis: float = 0.0
    angular_axis: float = 0.0
    button: Optional[Level] = None
    goal: Optional[Tuple[float, float, float]] = None
    answer: Optional[Tuple[int, int]] = None  # question id, SAME or MIRRORED


@dataclass
class StickMapping:
    """How the joystick's deflection becomes velocity (the teleop node's mapping)."""

    linear_scale: float = 0.5
    angular_scale: float = 0.9
    deadzone: float = 0.15


def _angle(a):
    return math.atan2(math.sin(a), math.cos(a))


#: A two-choice answer is right at least this often, guessing.
CHANCE = 0.5


def _rotation_angle(rotation):
    # The angle a person rotates through: the shorter way round (270 deg is 90 deg).
    turn = abs(rotation) % 360.0
    return min(turn, 360.0 - turn)


def median_response_time(profile, rotation):
    """Median s to answer a pair rotated by ``rotation`` deg: Shepard and Metzler's line,
    ``answer_base_time`` plus the angle (the shorter way round) over ``rotation_rate``."""
    return profile.answer_base_time + _rotation_angle(rotation) / profile.rotation_rate


def answer_accuracy(profile, rotation):
    """Probability of a right answer to a pair rotated by ``rotation`` deg: ``accuracy``
    less ``accuracy_loss`` per 180 deg, never below chance (:data:`CHANCE`)."""
    falling = profile.accuracy - profile.accuracy_loss * _rotation_angle(rotation) / 180.0
    return max(min(profile.accuracy, CHANCE), falling)


def _clip(value, limit=1.0):
    return max(-limit, min(limit, value))


class SimulatedOperator:
    """The model; call :meth:`step` at the joystick's rate and :meth:`head_pose` at the
    camera's rate, both with the simulation time."""

    def __init__(self, profile, waypoints, waypoint_radius, stick=None, seed=0):
        """waypoints: (name, x, y) in visiting order; none for a secondary-task-only session."""
        self.profile = check_profile(profile)
        # No waypoints: a secondary-task-only session (the paper's baseline), no robot.
        self.waypoints = [(str(n), float(x), float(y)) for n, x, y in waypoints]
        self.radius = float(waypoint_radius)
        self.stick = stick or StickMapping()
        self.rng = random.Random("operator-%d-%d" % (profile.participant, int(seed)))
        self.index = 0                 # next waypoint
        self.phase = Phase.WAITING
        self.count_until = 0.0
        self.leg_level = None
        self.pending = []              # (due time, ActionKind, payload)
        self.last_t = None
        self.last_level = None
        self.last_goal_click = -math.inf
        self.stall_decision = None     # when a stall next makes it decide to take over
        self.drive_mark = None         # (t, distance) of the last metre of teleop progress
        self.secondary_seen = False
        self.on_secondary = False      # attention on the secondary screen
        self.glance_until = -math.inf
        self.question_id = None
        self.question_needed = 0.0
        self.question_spent = 0.0
        self._noise = [0.0, 0.0]
        # head
        self._yaw = profile.yaw_offset
        self._wander = 0.0
        self._head_t = None
        self._dropout_until = -math.inf

    # --- attention -----------------------------------------------------------------------

    def looking_at_main(self, t):
        """True while the operator's eyes are on the main screen."""
        return not self.on_secondary or t < self.glance_until

    def _schedule(self, t, kind, payload=None, delay=None):
        self.pending.append((t + (self.profile.reaction_time if delay is None else delay),
                             kind, payload))

    def _press_for(self, t, level, current):
        if current is not None and int(current) != int(level):
            self._schedule(t, ActionKind.BUTTON, level)

    # --- the primary task ------------------------------------------------------------------

    def _goal_for(self, index, pose):
        _, x, y = self.waypoints[index]
        yaw = math.atan2(y - pose[1], x - pose[0]) if pose else 0.0
        return (x, y, yaw)

    def _start_leg(self, t, obs):
        self.phase = Phase.LEG
        self.drive_mark = None
        self.stall_decision = None
        self.last_goal_click = t  # an old goal shown aborted must not add a second click
        self._schedule(t, ActionKind.GOAL, self._goal_for(self.index, obs.pose))
        self.leg_level = Level.AUTONOMY if self.rng.random() < self.profile.autonomy_preference \
            else Level.TELEOP
        self._press_for(t, self.leg_level, obs.level)

    def _primary(self, t, obs, action):
        p = self.profile
        if self.phase is Phase.WAITING:
            self._start_leg(t, obs)
            return
        if self.phase is Phase.DONE:
            return
        name, wx, wy = self.waypoints[self.index]
        distance = math.hypot(wx - obs.pose[0], wy - obs.pose[1])
        if self.phase is Phase.LEG and distance <= self.radius:
            self.phase = Phase.COUNTING
            self.count_until = t + p.count_time * self.rng.uniform(0.7, 1.3)
        if self.phase is Phase.COUNTING:
            if t >= self.count_until:
                self.index += 1
                if self.index == len(self.waypoints):
                    self.phase = Phase.DONE
                else:
                    self._start_leg(t, obs)
            return
        if obs.goal_status == GOAL_STATUS_ABORTED and t - self.last_goal_click > 5.0:
            self.last_goal_click = t  # the click itself follows after the reaction time
            self._schedule(t, ActionKind.GOAL, self._goal_for(self.index, obs.pose))
        if obs.level == Level.AUTONOMY:
            if obs.speed < 0.05 and obs.goal_status == GOAL_STATUS_ACTIVE:
                # Each stall_patience of a stall it decides again: patience runs out.
                if self.stall_decision is None:
                    self.stall_decision = t + p.stall_patience
                elif t > self.stall_decision:
                    self.stall_decision = t + p.stall_patience
                    if self.rng.random() < p.takeover_probability:
                        self.leg_level = Level.TELEOP
                        self.drive_mark = None  # its own driving gets its full patience
                        self._schedule(t, ActionKind.BUTTON, Level.TELEOP)
            elif obs.speed > 0.1:
                self.stall_decision = None
        elif obs.level == Level.TELEOP:
            action.linear_axis, action.angular_axis = self._drive(obs, (wx, wy), distance)
            # Driving without getting closer for a long while, a person lets the robot try.
            if self.drive_mark is None or distance < self.drive_mark[1] - 1.0:
                self.drive_mark = (t, distance)
            elif t - self.drive_mark[0] > DRIVE_PATIENCE_FACTOR * p.stall_patience:
                self.drive_mark = (t, distance)
                self.leg_level = Level.AUTONOMY
                self.stall_decision = t + p.reaction_time + p.stall_patience  # let it try
                self._schedule(t, ActionKind.BUTTON, Level.AUTONOMY)

    def _drive(self, obs, waypoint, distance):
        """Pure pursuit along the displayed plan (or straight at the waypoint without one)."""
        p, s = self.profile, self.stick
        x, y, yaw = obs.pose
        target = waypoint
        plan = obs.plan or []
        if plan:
            nearest = min(range(len(plan)), key=lambda i: math.hypot(plan[i][0] - x,
                                                                      plan[i][1] - y))
            if math.hypot(plan[nearest][0] - x, plan[nearest][1] - y) < 2.0:
                target = plan[-1]
                for px, py in plan[nearest:]:
                    if math.hypot(px - x, py - y) >= p.lookahead:
                        target = (px, py)
                        break
        error = _angle(math.atan2(target[1] - y, target[0] - x) - yaw)
        turn = _clip(p.steering_gain * error / s.angular_scale)
        forward = 0.0 if abs(error) > 1.0 else p.drive_speed * (1.0 - abs(error) / 1.2)
        forward *= min(1.0, max(0.3, distance / 1.5))
        if obs.front_clearance < 0.9:  # a person eases off when the camera shows it close
            forward *= max(0.0, (obs.front_clearance - 0.45) / 0.45)
            if obs.front_clearance < 0.6:  # blocked: turn toward the more open side
                side = 1.0 if obs.left_clearance >= obs.right_clearance else -1.0
                turn = side * max(abs(turn), 0.6)
            if obs.front_clearance < 0.45:  # too close to turn freely: back off a little
                forward = -BACK_OFF
        # A turn swings the robot's corners out: not toward a side that is right there.
        if (turn > 0 and obs.left_clearance < 0.4) or (turn < 0 and obs.right_clearance < 0.4):
            turn = 0.0
        return self._stick(forward, 0), self._stick(turn, 1)

    def _stick(self, fraction, axis):
        """The stick deflection that gives ``fraction`` of full speed past the deadzone."""
        self._noise[axis] = 0.9 * self._noise[axis] + self.rng.gauss(
            0.0, self.profile.stick_noise * math.sqrt(1 - 0.9 ** 2))
        # Noise shakes the hand, it does not reverse it: a crawl forward stays forward.
        noisy = fraction + (self._noise[axis] if fraction else 0.0)
        fraction = _clip(noisy if noisy * fraction > 0 else 0.0)
        if abs(fraction) < 1e-3:
            return 0.0
        return _clip(math.copysign(self.stick.deadzone + (1 - self.stick.deadzone)
                                   * abs(fraction), fraction))

    # --- the secondary task ----------------------------------------------------------------

    def _secondary(self, t, dt, obs, action):
        p = self.profile
        if obs.secondary_active and not self.secondary_seen:
            self.secondary_seen = True
            delay = p.reaction_time
            if obs.level == Level.TELEOP and self.rng.random() < p.handover_probability:
                self._schedule(t, ActionKind.BUTTON, Level.AUTONOMY)
                delay += 0.5  # a look that the switch happened, then away
            self._schedule(t, ActionKind.ATTEND_SECONDARY, None, delay)
        elif not obs.secondary_active and self.secondary_seen:
            self.secondary_seen = False
            self.on_secondary = False
            self.question_id = None
        if not (self.on_secondary and obs.secondary_active):
            return
        question = obs.question
        if question is None or question.id == 0:
            return
        if question.id != self.question_id:
            self.question_id = question.id
            self.question_spent = 0.0
            self.question_needed = median_response_time(p, question.rotation) * math.exp(
                self.rng.gauss(0.0, p.answer_time_spread))
        if self.looking_at_main(t):
            return
        self.question_spent += dt
        if self.question_spent >= self.question_needed:
            right = self.rng.random() < answer_accuracy(p, question.rotation)
            answer = question.correct_answer if right else (
                MIRRORED if question.correct_answer == SAME else SAME)
            action.answer = (question.id, answer)
            self.question_needed = math.inf  # answered: not again while it is still shown
            if self.rng.random() < p.glance_probability:
                self.glance_until = t + p.glance_duration * self.rng.uniform(0.6, 1.4)

    def _on_level_change(self, t, obs):
        p = self.profile
        if self.on_secondary and obs.secondary_active and self.rng.random() < p.attention_pull:
            self.glance_until = max(self.glance_until, t + p.reaction_time + 1.0)
            if obs.level == Level.TELEOP and self.rng.random() < p.handover_probability:
                self._schedule(t, ActionKind.BUTTON, Level.AUTONOMY)

    # --- the tick ----------------------------------------------------------------------------

    def step(self, obs):
        """Advance to ``obs.t`` and return the :class:`Action` to take now."""
        t = obs.t
        dt = 0.0 if self.last_t is None else max(0.0, t - self.last_t)
        self.last_t = t
        action = Action()
        primary = bool(self.waypoints)
        if not obs.started or (primary and obs.pose is None):
            return action
        if obs.level != self.last_level:
            if self.last_level is not None:
                self._on_level_change(t, obs)
            self.last_level = obs.level
        self._secondary(t, dt, obs, action)
        if primary and self.looking_at_main(t):
            self._primary(t, obs, action)
        due = [item for item in self.pending if item[0] <= t]
        self.pending = [item for item in self.pending if item[0] > t]
        for _, kind, payload in due:
            if kind is ActionKind.BUTTON and action.button is None:
                if obs.level != payload:
                    action.button = payload
            elif kind is ActionKind.GOAL:
                action.goal = payload
                self.last_goal_click = t
            elif kind is ActionKind.ATTEND_SECONDARY and obs.secondary_active:
                self.on_secondary = True
        if not self.looking_at_main(t):
            action.linear_axis = action.angular_axis = 0.0  # hands off the stick
        return action

    # --- the head ----------------------------------------------------------------------------

    def head_pose(self, t):
        """(face_found, yaw in degrees) as the vision node would measure it at ``t``."""
        p = self.profile
        dt = 0.0 if self._head_t is None else max(0.0, t - self._head_t)
        self._head_t = t
        target = p.yaw_offset + (p.secondary_side * p.secondary_yaw
                                 if not self.looking_at_main(t) else 0.0)
        decay = math.exp(-dt / 2.0)  # the wander's 2 s correlation time
        self._wander = decay * self._wander + self.rng.gauss(0.0, p.yaw_wander) * math.sqrt(
            1 - decay ** 2)
        self._yaw += (target + self._wander - self._yaw) * (1 - math.exp(-dt / p.head_turn_time))
        if t >= self._dropout_until and self.rng.random() < p.dropout_rate / 60.0 * dt:
            self._dropout_until = t + self.rng.uniform(0.1, 0.6)
        if t < self._dropout_until or abs(self._yaw) > p.dropout_yaw:
            return False, math.nan
        return True, self._yaw + self.rng.gauss(0.0, p.measurement_noise)
