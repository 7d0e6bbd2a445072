"""One trial of the experiment: its schedule of degradations and its primary task.

The paper's trial: the operator visits waypoints in order (and counts the boxes at each);
once per trial a laser-noise period degrades the robot's autonomy and a secondary-task
period degrades the operator, at random times but overlapping. The schedule is drawn from
the trial's seed, so a trial is repeatable; the director node starts the secondary task
when it is due and the robot is on a leg (never while it stands at a waypoint counting
boxes), and the noise at its drawn offset after that.
"""
import math
import random
from dataclasses import asdict, dataclass, field
from typing import List, Optional, Tuple

import yaml

from caa_mi.message_constants import message_constants
from caa_mi.validation import require_positive
from caa_mi.yaml_file import read_yaml_file

# TrialEvent names and trial outcomes, as in caa_mi_msgs/TrialEvent.
# The trial's vocabulary is caa_mi_msgs': event names (TrialEvent), outcomes (TrialStatus),
# controllers and operators (TrialInfo).
_EVENT = message_constants("TrialEvent")
TRIAL_START = _EVENT["TRIAL_START"]
WAYPOINT_VISITED = _EVENT["WAYPOINT_VISITED"]
LASER_NOISE_START = _EVENT["LASER_NOISE_START"]
SECONDARY_TASK_START = _EVENT["SECONDARY_TASK_START"]
TRIAL_END = _EVENT["TRIAL_END"]
EXPERIMENTER_KEY = _EVENT["EXPERIMENTER_KEY"]
_STATUS = message_constants("TrialStatus")
COMPLETED = _STATUS["COMPLETED"]
TIMED_OUT = _STATUS["TIMED_OUT"]
INTERRUPTED = _STATUS["INTERRUPTED"]
_INFO = message_constants("TrialInfo")
MI = _INFO["CONTROLLER_MI"]
CAA_MI = _INFO["CONTROLLER_CAA_MI"]
BASELINE = _INFO["CONTROLLER_BASELINE"]
#: The controllers the experiment compares, in its counterbalanced order's terms.
CONTROLLERS = (MI, CAA_MI)
#: What a trial row's controller can be: a compared controller or the baseline session.
CONDITIONS = CONTROLLERS + (BASELINE,)
OPERATOR_SIMULATED = _INFO["OPERATOR_SIMULATED"]


def fitted_conditions(provenance, source="population"):
    """The conditions a simulated population's ``provenance`` mapping says it was fitted to
    (its ``fitted_to`` list), or None for one fitted to none; ValueError names the file."""
    if provenance is None:
        return None
    if not isinstance(provenance, dict):
        raise ValueError("%s: provenance must be a mapping" % source)
    fitted = provenance.get("fitted_to")
    if fitted is None or fitted == []:
        return None
    if not isinstance(fitted, list) or not set(fitted) <= set(CONDITIONS):
        raise ValueError("%s: provenance's fitted_to must list conditions of %s, not %r"
                         % (source, ", ".join(CONDITIONS), fitted))
    return list(fitted)
OPERATOR_HUMAN = _INFO["OPERATOR_HUMAN"]
#: Sessions (SecondaryTaskEvent's): a trial drives the robot; a baseline is the secondary
#: task alone, no robot.
SESSION_TRIAL = message_constants("SecondaryTaskEvent")["SESSION_TRIAL"]
SESSION_BASELINE = message_constants("SecondaryTaskEvent")["SESSION_BASELINE"]


#: How the laser-noise windows lie against the secondary task (ScheduleParameters.overlap):
#: nested: every window inside it (the paper's trials as this project ran them); partial:
#: each window half in, half out (one across its end, a second across its start);
#: independent: at random in the span the task may occupy, whatever its draw (the paper's
#: "at random"); area: when the robot enters a region of the route, as the original lab's
#: noise node could fire it.
NESTED, PARTIAL, INDEPENDENT, AREA = "nested", "partial", "independent", "area"
OVERLAPS = (NESTED, PARTIAL, INDEPENDENT, AREA)
#: The share of a partial window inside the secondary task is drawn from this range.
PARTIAL_SHARE = (0.25, 0.75)


@dataclass
class ScheduleParameters:
    """Ranges the schedule is drawn from (seconds of sim time after the trial starts).

    The secondary task starts uniformly in [secondary_earliest, secondary_latest]. Its
    noise_windows laser-noise windows of noise_period each lie as ``overlap`` says
    (:data:`OVERLAPS`). nested: the task is split into as many slots (after its first
    noise_offset_min s), and each window starts noise_offset_min to noise_offset_max into
    its slot, ending inside it where it fits; one window is the paper's trial, overlapping
    while the robot is still on the leg it was driving when the task began. partial: at most
    two windows, a share of PARTIAL_SHARE of each inside the task, the first across its end,
    the second across its start. independent: uniformly over [secondary_earliest,
    secondary_latest + secondary_duration], never overlapping one another. area: each window
    fires when the robot, driving a leg of the route, enters the region beyond the line
    across that leg at a point drawn 30-70% along it, one leg each. A region bounded across
    the leg, not a disc round the point, since the robot's path around obstacles may pass
    the point metres to one side, and its progress along the leg cannot skip the line.
    """

    secondary_earliest: float = 35.0
    secondary_latest: float = 110.0
    secondary_duration: float = 60.0
    noise_period: float = 15.0
    noise_offset_min: float = 3.0
    noise_offset_max: float = 12.0
    noise_windows: int = 1
    overlap: str = NESTED
    #: The secondary task's difficulty: its largest rotation (deg; the task's max_rotation,
    #: the same value), recorded with the schedule.
    max_rotation: float = 180.0

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("secondary_duration", "noise_period"))
        if not 0 <= self.secondary_earliest <= self.secondary_latest < math.inf:
            raise ValueError("parameters must satisfy 0 <= secondary_earliest <= "
                             "secondary_latest (finite)")
        if not (0 <= self.noise_offset_min <= self.noise_offset_max < math.inf
                and self.noise_offset_min < self.secondary_duration):
            raise ValueError("parameters must satisfy 0 <= noise_offset_min <= "
                             "noise_offset_max and noise_offset_min < secondary_duration: "
                             "the noise must start while the secondary task runs")
        if isinstance(self.noise_windows, bool) or not isinstance(self.noise_windows, int) \
                or self.noise_windows < 1:
            raise ValueError("parameter noise_windows = %r is out of range: it must be a "
                             "whole number >= 1" % (self.noise_windows,))
        if self.overlap not in OVERLAPS:
            raise ValueError("parameter overlap = %r is not one of %s"
                             % (self.overlap, ", ".join(OVERLAPS)))
        if not 0 <= self.max_rotation <= 360:
            raise ValueError("parameter max_rotation = %r is out of range: it must be in "
                             "[0, 360]" % (self.max_rotation,))
        n, period = self.noise_windows, self.noise_period
        if self.overlap == NESTED and n > 1 and \
                n * period > self.secondary_duration - self.noise_offset_min:
            raise ValueError("overlap nested: %d windows of %g s do not fit in the secondary "
                             "task's %g s after its first %g s (noise_windows x noise_period "
                             "<= secondary_duration - noise_offset_min)" % (
                                 n, period, self.secondary_duration, self.noise_offset_min))
        if self.overlap == PARTIAL and n > 2:
            raise ValueError("overlap partial lays a window across each end of the secondary "
                             "task: noise_windows must be 1 or 2, not %d" % n)
        if self.overlap == PARTIAL and period * PARTIAL_SHARE[1] > self.secondary_duration / n:
            raise ValueError("overlap partial: %g s of noise inside a %g s secondary task "
                             "would fill it; shorten noise_period" % (
                                 period * PARTIAL_SHARE[1] * n, self.secondary_duration))
        span = self.secondary_latest + self.secondary_duration - self.secondary_earliest
        if self.overlap == INDEPENDENT and n * period > span:
            raise ValueError("overlap independent: %d windows of %g s do not fit in the %g s "
                             "from secondary_earliest to secondary_latest + "
                             "secondary_duration" % (n, period, span))
        return self


@dataclass
class TrialSchedule:
    """When each degradation window is due, in seconds of sim time after the trial start.

    noise_starts: each window's start, drawn with the secondary task at secondary_start; a
    nested or partial window keeps its offset to the task when the task starts later (the
    director waits for the robot to be on a leg), an independent one its time. An area
    trial has no noise_starts but noise_areas: [x, y, end_x, end_y] in the map frame, the
    point on a leg where its region begins and the leg's end (its waypoint).
    max_rotation: the secondary task's largest rotation (deg), its difficulty.
    """

    seed: int
    secondary_start: float
    secondary_duration: float
    noise_period: float
    noise_starts: List[float] = field(default_factory=list)
    overlap: str = NESTED
    noise_areas: List[List[float]] = field(default_factory=list)
    max_rotation: float = 180.0

    @property
    def noise_windows(self):
        """How many laser-noise windows the trial has."""
        return len(self.noise_areas) if self.overlap == AREA else len(self.noise_starts)

    def noise_offsets(self):
        """Each window's start relative to the secondary task's (nested and partial)."""
        return [start - self.secondary_start for start in self.noise_starts]

    def describe(self):
        """The schedule in words, for the logs."""
        if self.overlap == AREA:
            noise = "noise on passing %s" % ", ".join(
                describe_area(a) for a in self.noise_areas)
        else:
            noise = "noise at %s" % ", ".join("%.0f s" % t for t in self.noise_starts)
        return "secondary task at %.0f s for %.0f s (rotations up to %g deg), %s for %.0f s " \
               "each (%s)" % (self.secondary_start, self.secondary_duration,
                              self.max_rotation, noise, self.noise_period, self.overlap)

    def to_yaml(self):
        """The schedule as YAML, as recorded in caa_mi_msgs/TrialInfo."""
        return yaml.safe_dump(asdict(self), sort_keys=True)

    @classmethod
    def from_yaml(cls, text):
        """The schedule of ``to_yaml``'s text (or of an older one, with a single
        noise_start); ValueError naming what is missing or wrong."""
        try:
            plan = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise ValueError("the schedule is not YAML: %s" % error) from None
        if not isinstance(plan, dict):
            raise ValueError("the schedule must be a mapping with secondary_start, "
                             "secondary_duration, noise_starts and noise_period")
        values = {"seed": plan.get("seed", 0)}
        for key in ("secondary_start", "secondary_duration", "noise_period"):
            values[key] = _seconds(key, plan.get(key))
        values["max_rotation"] = _seconds("max_rotation", plan.get("max_rotation", 180.0))
        if "noise_starts" not in plan and "noise_start" in plan:
            plan["noise_starts"] = [plan["noise_start"]]  # one window, as written before
        starts = plan.get("noise_starts", [])
        if not isinstance(starts, list):
            raise ValueError("schedule: noise_starts = %r must be a list of s" % (starts,))
        values["noise_starts"] = [_seconds("noise_starts", v, negative=False) for v in starts]
        values["overlap"] = plan.get("overlap", NESTED)
        if values["overlap"] not in OVERLAPS:
            raise ValueError("schedule: overlap = %r is not one of %s"
                             % (values["overlap"], ", ".join(OVERLAPS)))
        areas = plan.get("noise_areas", [])
        if not isinstance(areas, list) or not all(
                isinstance(a, list) and len(a) == 4 and all(
                    isinstance(v, (int, float)) and not isinstance(v, bool)
                    and math.isfinite(v) for v in a) for a in areas):
            raise ValueError("schedule: noise_areas = %r must be a list of [x, y, end_x, "
                             "end_y]" % (areas,))
        values["noise_areas"] = [[float(v) for v in a] for a in areas]
        return cls(**values)


def describe_area(area):
    """An area window's region in words: where it begins on its leg, and the leg's end."""
    return "(%.1f, %.1f) on the way to (%.1f, %.1f)" % tuple(area)


def area_entered(area, x, y, heading_for):
    """True once the robot at (x, y), driving towards the waypoint at ``heading_for`` (x, y),
    is in an area window's region: on that window's leg (its end within 1 mm of
    ``heading_for``), at or past the line across the leg at the window's point."""
    px, py, ex, ey = area
    on_leg = heading_for is not None and math.hypot(heading_for[0] - ex,
                                                    heading_for[1] - ey) <= 1e-3
    return on_leg and (x - px) * (ex - px) + (y - py) * (ey - py) >= 0.0


def _seconds(key, value, negative=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or (value < 0 and not negative):
        raise ValueError("schedule: %s = %r must be a number of s >= 0" % (key, value))
    return float(value)


def route_legs(waypoints):
    """The legs between consecutive waypoints ((name, x, y) in visiting order)."""
    return list(zip(waypoints, waypoints[1:]))


def draw_schedule(seed, parameters=None, waypoints=()):
    """Draw the trial's schedule from ``seed``; the same seed gives the same schedule.
    waypoints: the route ((name, x, y) in visiting order), for overlap area."""
    p = (parameters or ScheduleParameters()).validate()
    rng = random.Random("schedule-%d" % int(seed))
    secondary_start = rng.uniform(p.secondary_earliest, p.secondary_latest)
    n, period, duration = p.noise_windows, p.noise_period, p.secondary_duration
    starts, areas = [], []
    if p.overlap == NESTED:
        slot = (duration - p.noise_offset_min) / n
        # One window: start offset_min..offset_max in, ending inside the task where it fits.
        room = min(p.noise_offset_max - p.noise_offset_min, max(0.0, slot - period))
        for k in range(n):
            earliest = p.noise_offset_min + k * slot
            starts.append(secondary_start + rng.uniform(earliest, earliest + room))
    elif p.overlap == PARTIAL:
        across_end = secondary_start + duration - period * rng.uniform(*PARTIAL_SHARE)
        starts.append(across_end)
        if n == 2:
            starts.append(secondary_start - period * (1 - rng.uniform(*PARTIAL_SHARE)))
    elif p.overlap == INDEPENDENT:
        # n non-overlapping windows uniformly over the span: n points in the span less the
        # windows' length, sorted, each pushed on by the windows before it.
        free = p.secondary_latest + duration - p.secondary_earliest - n * period
        points = sorted(rng.uniform(0.0, free) for _ in range(n))
        starts = [p.secondary_earliest + point + k * period for k, point in enumerate(points)]
    else:
        legs = route_legs(list(waypoints))
        if n > len(legs):
            raise ValueError("overlap area: %d noise windows need as many legs between "
                             "waypoints, the route has %d" % (n, len(legs)))
        for (_, x0, y0), (_, x1, y1) in sorted(rng.sample(legs, n), key=legs.index):
            along = rng.uniform(0.3, 0.7)
            areas.append([round(x0 + along * (x1 - x0), 3), round(y0 + along * (y1 - y0), 3),
                          float(x1), float(y1)])
    return TrialSchedule(seed=int(seed), secondary_start=round(secondary_start, 3),
                         secondary_duration=duration, noise_period=period,
                         noise_starts=[round(t, 3) for t in starts], overlap=p.overlap,
                         noise_areas=areas, max_rotation=p.max_rotation)


class WaypointTracker:
    """Counts the waypoints visited, in order: only the next one counts when reached.

    waypoints: (name, x, y) in visiting order; radius: metres within which the robot's
    centre counts as at the waypoint. The director and the bag's metrics both use this, so
    a live trial and its analysis agree on what was visited.
    """

    def __init__(self, waypoints, radius):
        if not radius > 0:
            raise ValueError("waypoint radius must be > 0, not %r" % radius)
        self.waypoints = [(str(n), float(x), float(y)) for n, x, y in waypoints]
        self.radius = float(radius)
        self.visited: List[Tuple[str, float]] = []

    @property
    def done(self):
        """True once every waypoint has been visited."""
        return len(self.visited) == len(self.waypoints)

    @property
    def next_waypoint(self) -> Optional[Tuple[str, float, float]]:
        """The waypoint to visit next, or None when all are visited."""
        return None if self.done else self.waypoints[len(self.visited)]

    def near_any(self, x, y):
        """True while (x, y) is within the radius of any waypoint."""
        return any(math.hypot(x - wx, y - wy) <= self.radius for _, wx, wy in self.waypoints)

    def update(self, x, y, t):
        """Record the robot at (x, y) at time t; return the waypoint's name if it was reached."""
        target = self.next_waypoint
        if target is None or math.hypot(x - target[1], y - target[2]) > self.radius:
            return None
        self.visited.append((target[0], t))
        return target[0]


class WaypointsError(ValueError):
    """A waypoints list or file that cannot be used, with where and what is wrong."""


def parse_waypoints(entries, source):
    """The (name, x, y) of a YAML ``waypoints:`` list, in visiting order.

    entries: a list of mappings with a unique ``name`` and a finite 2-number ``position``;
    source: the file's name, for the errors (WaypointsError).
    """
    if entries is None:
        return []
    if not isinstance(entries, list):
        raise WaypointsError("%s: waypoints: expected a list, found %r" % (source, entries))
    waypoints, names = [], set()
    for i, entry in enumerate(entries):
        where = "%s: waypoints[%d]" % (source, i)
        if not isinstance(entry, dict) or "name" not in entry:
            raise WaypointsError("%s: expected a mapping with a name and a position" % where)
        name = str(entry["name"])
        if name in names:
            raise WaypointsError("%s: waypoint %s is defined twice" % (where, name))
        names.add(name)
        position = entry.get("position")
        try:
            x, y = (float(v) for v in position)
        except (TypeError, ValueError):
            raise WaypointsError("%s.position: expected 2 numbers, found %r"
                                 % (where, position)) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise WaypointsError("%s.position: %r is not finite" % (where, position))
        waypoints.append((name, x, y))
    return waypoints


def read_waypoints(path):
    """The waypoints of a YAML file with a ``waypoints:`` list: a simulated world (caa_mi_sim's
    worlds/) or a lab's own site, positions in the map frame. Raises WaypointsError."""
    data = read_yaml_file(path, WaypointsError)
    if not isinstance(data, dict):
        raise WaypointsError("%s: expected a mapping with a waypoints list" % path)
    return parse_waypoints(data.get("waypoints"), path)
