"""One navigation goal at a time, as move_base runs it: plan, follow, recover, or abort.

Recovery when stuck (no valid trajectory for controller_patience, or no progress for
oscillation_timeout), or when no plan was found for planner_patience: clear the laser
obstacles and replan, then rotate in place once; if the robot is still stuck, or still has
no plan, after that it aborts. As in move_base, oscillation_timeout 0 turns the progress
check off and recovery_behavior_enabled false means no recoveries at all: such a goal
aborts at once. A goal outside the map or in a mapped obstacle aborts when it is sent; a
goal that cannot be planned aborts, after the recoveries, with the planner's reason (no
path, or a goal the laser obstacles cover). Clearing matters after laser noise: its
phantom obstacles stay in the costmap where no clean beam passes again, and can wall the
robot in.
"""
import enum
import math
from dataclasses import dataclass

import numpy as np

from caa_mi.validation import require_at_least, require_positive
from caa_mi_sim.grid import inside
from caa_mi_sim.navigation.costmap import INSCRIBED
from caa_mi_sim.navigation.global_planner import PlanCache, plan, plan_along



class GoalState(str, enum.Enum):
    """Where the navigator's goal stands (the values read as move_base users say them)."""

    IDLE = "idle"
    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    ABORTED = "aborted"


class RecoveryStage(enum.Enum):
    """How far the recoveries of a stuck or unplannable goal have escalated, in the order
    they run (a recovery under way gives its value as the step's reason: "recovery:
    rotating")."""

    NONE = "none"                # none since the goal started or last made progress
    CLEARED = "costmap cleared"  # the laser obstacles cleared and the path replanned
    ROTATING = "rotating"        # turning in place, one full circle
    ROTATED = "rotated"          # both tried: stuck once more, the goal aborts


#: How far from 1 a goal quaternion's length may be and still be normalised and used.
QUATERNION_LENGTH_TOLERANCE = 0.01
#: How far from vertical (1 - cos of the angle) the goal's z axis may be: move_base's 1e-3.
QUATERNION_TILT_TOLERANCE = 1e-3


def goal_yaw(x, y, z, w):
    """The heading of a goal orientation (a quaternion), as move_base's check takes it.

    A nearly unit quaternion is normalised; one that is not finite, far from unit length
    (the all-zero one a goal left unset carries) or tilted off the vertical raises
    ValueError with the reason, and the goal must be aborted rather than read as yaw 0.
    """
    values = (x, y, z, w)
    if not all(math.isfinite(v) for v in values):
        raise ValueError("the goal's orientation is not finite")
    length = math.sqrt(sum(v * v for v in values))
    if abs(length - 1.0) > QUATERNION_LENGTH_TOLERANCE:
        raise ValueError("the goal's orientation (%g, %g, %g, %g) is not a unit quaternion "
                         "(length %.3g): set it, e.g. w = 1 for yaw 0" % (values + (length,)))
    x, y, z, w = (v / length for v in values)
    up = 1.0 - 2.0 * (x * x + y * y)  # z of the rotated z axis
    if up < 1.0 - QUATERNION_TILT_TOLERANCE:
        raise ValueError("the goal's orientation tilts its z axis off the vertical: a "
                         "navigation goal may only turn about z")
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


#: m: a replan keeps the path being followed only while the robot is this near it (after a
#: stretch of teleoperation it may be anywhere).
KEEP_DISTANCE = 1.0


@dataclass
class NavigatorParameters:
    """move_base's own parameters (names as move_base users know them)."""

    planner_frequency: float = 1.0     # Hz; replanning also happens when the path is blocked
    controller_frequency: float = 5.0  # Hz
    planner_patience: float = 5.0      # s without a plan before the recoveries (then aborting)
    controller_patience: float = 15.0  # s without a valid command before aborting
    oscillation_timeout: float = 10.0  # s without oscillation_distance of progress: stuck (0: off)
    oscillation_distance: float = 0.5  # m
    xy_goal_tolerance: float = 0.2     # m, the lab's
    yaw_goal_tolerance: float = 0.1    # rad, the lab's
    goal_timeout: float = 600.0        # s; 0 disables
    recovery_rotation_speed: float = 0.6  # rad/s
    neutral_cost_factor: float = 3.0   # global planner: weight of the inflation cost
    planner_coarse_factor: int = 3     # global planner: coarse grid cells per side (1: off)
    planner_corridor_width: float = 1.0  # m around the coarse plan searched on the fine grid
    #: A replan keeps the way round being followed (the best plan within
    #: planner_corridor_width of the followed path) while that costs at most this fraction
    #: more than the new plan. With an obstacle square on the line to the goal the two ways
    #: round cost about the same, and the laser, seeing more of the side the robot faces,
    #: makes that side the dearer: taking the cheaper plan at each 1 Hz replan turned the
    #: robot back and forth until it stopped in front of the obstacle (the arena's rubble_1:
    #: of 24 lockstep first legs 3 stalled and 11 more lost 2-7 s; 0.3 gave every one
    #: 34.3-34.9 s). 0: off, as move_base's planners.
    plan_hysteresis: float = 0.3
    recovery_behavior_enabled: bool = True  # false: a stuck goal aborts, no recoveries

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("planner_frequency", "controller_frequency", "planner_patience",
                     "controller_patience", "oscillation_distance",
                     "xy_goal_tolerance", "yaw_goal_tolerance", "recovery_rotation_speed"))
        require_at_least(self, ("goal_timeout", "oscillation_timeout", "plan_hysteresis"), 0,
                         "0 turns it off")
        return self


@dataclass
class Step:
    """What the navigator wants now."""

    linear: float
    angular: float
    status: str
    reason: str = ""


def _angle(a):
    return math.atan2(math.sin(a), math.cos(a))


class Navigator:
    """Runs one goal over a :class:`Costmap` with a :class:`LocalPlanner`."""

    def __init__(self, costmap, local_planner, parameters=None):
        self.costmap = costmap
        self.local = local_planner
        self.p = (parameters or NavigatorParameters()).validate()
        self.goal = None
        self.path = None
        self.status = GoalState.IDLE
        self.reason = ""
        self.recovery = RecoveryStage.NONE
        self._plans = PlanCache()  # the control loop's own: make_plan runs on other threads

    def set_goal(self, x, y, yaw, pose, now):
        """Start a new goal (replacing any); return the Step (ABORTED at once if unplannable
        because the goal is outside the map or in an obstacle)."""
        self.goal = (float(x), float(y), float(yaw))
        self.status = GoalState.ACTIVE
        self.reason = ""
        self._goal_start = now
        self._last_plan = -math.inf
        self._plan_ok_at = now
        self._valid_cmd_at = now
        self._progress = (pose[0], pose[1], now)
        self.recovery = RecoveryStage.NONE
        self._xy_reached = False
        self.path = None
        result = self._replan(pose, now)
        if result.goal_invalid:
            return self._finish(GoalState.ABORTED, result.reason)
        return Step(0.0, 0.0, GoalState.ACTIVE)

    def cancel(self):
        """Drop the goal; the robot stops."""
        self.goal = None
        self.status = GoalState.IDLE

    def make_plan(self, start, goal, costmap=None):
        """A plan between two points without touching the goal (~make_plan), over
        ``costmap`` (a :meth:`Costmap.snapshot`, to plan outside the node's lock) or the
        navigator's own."""
        return self._plan(costmap, start, goal)

    def _plan(self, costmap, start, goal, cache=None):
        return plan(self.costmap if costmap is None else costmap, start, goal,
                    self.p.neutral_cost_factor, self.p.planner_corridor_width,
                    self.p.planner_coarse_factor, cache)

    def _replan(self, pose, now):
        self._last_plan = now
        result = self._plan(self.costmap, pose[:2], self.goal[:2], self._plans)
        if result.ok:
            self.path = self._kept_path(pose, result) or result.points
            self.local.set_path(self.costmap, self.path)
            self._plan_ok_at = now
        return result

    def _kept_path(self, pose, result):
        """The best path the same way round as the one being followed (within
        planner_corridor_width of its rest, from the point nearest the robot), when the
        robot is within KEEP_DISTANCE of it and it costs at most plan_hysteresis more than
        the new plan ``result``; else None."""
        if not self.path or self.p.plan_hysteresis <= 0:
            return None
        _, nearest = self.local.local_goal(pose)
        rest = self.path[nearest:]
        if math.hypot(rest[0][0] - pose[0], rest[0][1] - pose[1]) > KEEP_DISTANCE:
            return None
        same = plan_along(self.costmap, pose[:2], self.goal[:2], rest,
                          self.p.planner_corridor_width, self.p.neutral_cost_factor)
        if same.ok and same.cost <= result.cost * (1 + self.p.plan_hysteresis):
            return same.points
        return None

    def _path_blocked(self, pose):
        if not self.path:
            return True
        _, nearest = self.local.local_goal(pose)
        ahead = np.asarray(self.path[nearest + 4:][::2])  # the cells by the robot may be inflated
        if ahead.size == 0:
            return False
        rows, cols = self.costmap.world_to_cell(ahead[:, 0], ahead[:, 1])
        on_grid = inside(rows, cols, self.costmap.shape)
        return bool((self.costmap.costs[rows[on_grid], cols[on_grid]] >= INSCRIBED).any())

    def _recovering(self):
        """The Step of the recovery under way, its reason named by the stage."""
        rotating = self.recovery is RecoveryStage.ROTATING
        return Step(0.0, self.p.recovery_rotation_speed if rotating else 0.0, GoalState.ACTIVE,
                    "recovery: %s" % self.recovery.value)

    def _finish(self, status, reason=""):
        self.status = status
        self.reason = reason
        self.goal = None
        return Step(0.0, 0.0, status, reason)

    def update(self, pose, velocity, now):
        """One controller cycle at ``pose`` (x, y, yaw) moving at ``velocity`` (v, w)."""
        if self.goal is None:
            return Step(0.0, 0.0, self.status, self.reason)
        p = self.p
        if p.goal_timeout and now - self._goal_start > p.goal_timeout:
            return self._finish(GoalState.ABORTED, "timed out after %.0f s" % p.goal_timeout)
        gx, gy, gyaw = self.goal
        distance = math.hypot(gx - pose[0], gy - pose[1])
        if distance <= p.xy_goal_tolerance or self._xy_reached:
            self._xy_reached = True  # latched, as latch_xy_goal_tolerance: turning may drift
            error = _angle(gyaw - pose[2])
            if abs(error) <= p.yaw_goal_tolerance:
                return self._finish(GoalState.SUCCEEDED, "goal reached")
            speed = max(self.local.p.min_rot_vel, min(self.local.p.max_rot_vel, abs(error)))
            return Step(0.0, math.copysign(speed, error), GoalState.ACTIVE)
        if self.recovery is RecoveryStage.ROTATING:
            if now < self._rotate_until:
                return self._recovering()
            self.recovery = RecoveryStage.ROTATED
            self._progress = (pose[0], pose[1], now)
            self._valid_cmd_at = now
            self._replan(pose, now)
        due = now - self._last_plan >= 1.0 / p.planner_frequency
        if due or self.path is None or self._path_blocked(pose):
            result = self._replan(pose, now)
            if not result.ok:
                if now - self._plan_ok_at > p.planner_patience:
                    # As move_base: the next recovery at once, each time planning fails
                    # after the patience ran out (it is not renewed by a recovery).
                    return self._recover(pose, now, result.reason)
                return Step(0.0, 0.0, GoalState.ACTIVE, result.reason)
        command = self.local.compute(self.costmap, pose, velocity, 1.0 / p.controller_frequency)
        px, py, _ = self._progress
        if math.hypot(pose[0] - px, pose[1] - py) >= p.oscillation_distance:
            self._progress = (pose[0], pose[1], now)
            self.recovery = RecoveryStage.NONE
        no_progress = (p.oscillation_timeout > 0
                       and now - self._progress[2] > p.oscillation_timeout)
        if command is not None:
            self._valid_cmd_at = now
            if not no_progress:
                return Step(command[0], command[1], GoalState.ACTIVE)
        elif now - self._valid_cmd_at <= p.controller_patience:
            return Step(0.0, 0.0, GoalState.ACTIVE, "no valid trajectory")
        why = ("no progress for %.0f s" % p.oscillation_timeout if no_progress
               else "no valid trajectory for %.0f s" % p.controller_patience)
        # Stuck: each recovery with a fresh allowance of time to make progress.
        self._progress = (pose[0], pose[1], now)
        self._valid_cmd_at = now
        # Where, so that a log says whether the robot was wedged or dithering in the open.
        return self._recover(pose, now, "stuck at (%.2f, %.2f, yaw %.0f deg): %s" % (
            pose[0], pose[1], math.degrees(pose[2]), why))

    def _recover(self, pose, now, why):
        """The next recovery for a goal that is stuck or has no plan (``why``), or the
        abort once both have run or recoveries are off."""
        if not self.p.recovery_behavior_enabled:
            return self._finish(GoalState.ABORTED, "%s (recovery behaviours are off)" % why)
        if self.recovery is RecoveryStage.NONE:
            self.recovery = RecoveryStage.CLEARED
            self.costmap.clear_obstacles()
            self._replan(pose, now)
            return self._recovering()
        if self.recovery is RecoveryStage.CLEARED:
            self.recovery = RecoveryStage.ROTATING
            self._rotate_until = now + 2 * math.pi / self.p.recovery_rotation_speed
            return self._recovering()
        return self._finish(GoalState.ABORTED, "%s, after clearing the costmap and rotating in "
                            "place" % why)
