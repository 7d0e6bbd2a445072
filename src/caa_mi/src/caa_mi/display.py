"""What the operator's display shows as text, and the robot's footprint; no ROS.

Debian's rviz has no overlay-text plugin, so the operator display node draws the LOA and
the robot's status as a text marker above the robot. This module decides what that text
says and its colour; the node only converts messages.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

from caa_mi.loa import Initiator, Level
from caa_mi.validation import require_positive

# actionlib_msgs/GoalStatus numbers (the core does not import ROS messages).
PENDING, ACTIVE, PREEMPTED, SUCCEEDED, ABORTED, REJECTED = 0, 1, 2, 3, 4, 5
PREEMPTING, RECALLING, RECALLED, LOST = 6, 7, 8, 9

# What a user reads for each status; for an aborted or rejected goal move_base's own text
# follows, since that is the only place that says why (e.g. "no path to the goal").
_GOAL_PHRASES = {PENDING: "goal pending", ACTIVE: "goal active", PREEMPTED: "goal cancelled",
                 SUCCEEDED: "goal reached", ABORTED: "aborted", REJECTED: "rejected",
                 PREEMPTING: "cancelling goal", RECALLING: "recalling goal",
                 RECALLED: "goal recalled", LOST: "goal lost"}
_EXPLAINED = (ABORTED, REJECTED)

_LEVEL_NAMES = {Level.STOP: "STOPPED", Level.TELEOP: "TELEOPERATION",
                Level.AUTONOMY: "AUTONOMY"}
_INITIATOR_NAMES = {Initiator.SYSTEM: "system", Initiator.OPERATOR: "operator",
                    Initiator.AI: "AI"}

RGBA = Tuple[float, float, float, float]
# One colour per LOA: red stop, blue teleoperation, green autonomy. The text is read over
# the map's light-grey free cells, so the colours are dark and saturated (and so unlike the
# bright laser red and plan green of rviz/operator.rviz). Unknown (nothing yet): dark grey.
LEVEL_COLOURS = {Level.STOP: (0.85, 0.0, 0.0, 1.0), Level.TELEOP: (0.0, 0.25, 0.9, 1.0),
                 Level.AUTONOMY: (0.0, 0.5, 0.0, 1.0)}
UNKNOWN_COLOUR = (0.2, 0.2, 0.2, 1.0)


@dataclass
class OperatorDisplayParameters:
    """The operator display node's parameters, defaults as in config/operator_display.yaml."""

    rate: float = 2.0               # Hz at which the status text and footprint are published
    robot_frame: str = "base_link"  # frame of the text marker and the footprint polygon
    footprint_length: float = 0.99  # m along x, as move_base's footprint_length
    footprint_width: float = 0.67   # m along y, as move_base's footprint_width
    text_height: float = 0.5        # m, height of one line of text (marker scale.z)
    text_z: float = 1.5             # m above robot_frame's origin: the text's anchor
    timeout: float = 2.0            # s after which odometry or a goal status is stale

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("rate", "footprint_length", "footprint_width", "text_height",
                                "timeout"))
        if not math.isfinite(self.text_z):
            raise ValueError("parameter text_z = %r is out of range: it must be finite"
                             % self.text_z)
        if not self.robot_frame:
            raise ValueError("parameter robot_frame is empty: name the robot's base frame")
        return self


@dataclass
class StatusText:
    """The lines to show and their colour (RGBA, 0-1)."""

    lines: List[str]
    colour: RGBA

    @property
    def text(self):
        """The lines joined for a text marker."""
        return "\n".join(self.lines)


def level_line(level: Optional[int], initiator: Optional[int]) -> str:
    """The LOA line, e.g. "LOA: AUTONOMY (switched by AI)"; ``level`` None: not yet known.

    A number outside the enums is shown as such rather than raising: the display must keep
    running on whatever a misbehaving publisher sends, and show it.
    """
    if level is None:
        return "LOA: unknown (no loa_state yet)"
    try:
        name = _LEVEL_NAMES[Level(level)]
    except ValueError:
        name = "level %d?" % level
    if initiator is None:
        return "LOA: %s" % name
    try:
        who = _INITIATOR_NAMES[Initiator(initiator)]
    except ValueError:
        who = "initiator %d?" % initiator
    return "LOA: %s (switched by %s)" % (name, who)


def speed_line(speed: Optional[float]) -> str:
    """The speed line in m/s, e.g. "Speed: 0.42 m/s"; None: no fresh odometry."""
    if speed is None or not math.isfinite(speed):
        return "Speed: no odometry"
    # -0.00 would read as reversing to an operator: show a standing robot as 0.00.
    if abs(speed) < 0.005:
        speed = 0.0
    return "Speed: %.2f m/s" % speed


def goal_phrase(status: Optional[int], text: str = "") -> str:
    """What a navigation goal status means to the operator.

    ``status`` is an actionlib_msgs/GoalStatus number, ``text`` that status's text; None
    means no goal. Aborted and rejected goals carry move_base's text ("aborted: no path").
    """
    if status is None:
        return "no goal"
    phrase = _GOAL_PHRASES.get(status)
    if phrase is None:
        return "status %d%s" % (status, ": " + text if text else "")
    if status in _EXPLAINED and text:
        return "%s: %s" % (phrase, text)
    return phrase


def goal_line(status: Optional[int], text: str = "", navigation: bool = True) -> str:
    """The navigation line, e.g. "Navigation: goal active".

    ``navigation`` False: no fresh status from the navigation at all, which is not the same
    as "no goal" (move_base is not running, or its status is not reaching this node).
    """
    if not navigation:
        return "Navigation: no status"
    return "Navigation: " + goal_phrase(status, text)


def status_text(level: Optional[int], initiator: Optional[int], speed: Optional[float],
                goal_status: Optional[int], goal_text: str = "",
                navigation: bool = True) -> StatusText:
    """Everything the text marker shows: LOA, speed, navigation goal, in that order.

    The colour follows the LOA so that the mode is readable at a glance; grey while the LOA
    is unknown or not one of the three levels.
    """
    lines = [level_line(level, initiator), speed_line(speed),
             goal_line(goal_status, goal_text, navigation)]
    try:
        colour = LEVEL_COLOURS[Level(level)] if level is not None else UNKNOWN_COLOUR
    except ValueError:
        colour = UNKNOWN_COLOUR
    return StatusText(lines, colour)


def planar_speed(vx: float, vy: float) -> float:
    """The robot's speed from its twist: the planar norm, negative when driving backwards."""
    return math.copysign(math.hypot(vx, vy), vx)


def latest_goal(statuses):
    """The goal the operator cares about among ``(stamp, status, text)`` tuples, or None.

    move_base keeps finished goals in its status array for a while, so the newest goal (the
    largest stamp; the later entry on a tie, as actionlib appends) is the current one.
    """
    best = None
    for index, entry in enumerate(statuses):
        key = (entry[0], index)
        if best is None or key >= best[0]:
            best = (key, entry)
    return None if best is None else best[1]


TERMINAL = (PREEMPTED, SUCCEEDED, ABORTED, REJECTED, RECALLED, LOST)


class GoalMemory:
    """The goal status to show, remembered after move_base forgets the goal.

    actionlib drops a finished goal from its status array a few seconds after it ends
    (status_list_timeout, 5 s), but "goal reached" or "aborted: <why>" must stay on the
    screen until the operator sends the next goal.
    """

    def __init__(self):
        self.last = None  # (stamp, status, text) of the newest goal seen

    def update(self, statuses):
        """Take one status array as ``(stamp, status, text)`` tuples; return what to show.

        Returns ``(status, text)``, or None for no goal. An empty array keeps the last goal
        only if it had ended: a goal that vanished while active was not seen to end.
        """
        newest = latest_goal(statuses)
        if newest is not None:
            self.last = newest
        elif self.last is not None and self.last[1] not in TERMINAL:
            self.last = None
        return None if self.last is None else self.last[1:]


def footprint_corners(length: float, width: float) -> List[Tuple[float, float]]:
    """The corners of a rectangular footprint centred on the base frame's origin.

    Counter-clockwise from front left, x forward and y left (REP 103), as move_base's
    ``footprint`` parameter lists them.
    """
    if not (length > 0 and width > 0 and math.isfinite(length) and math.isfinite(width)):
        raise ValueError("footprint %r x %r: length and width must be finite and > 0"
                         % (length, width))
    hx, hy = length / 2.0, width / 2.0
    return [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
