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
from dataclasses import asdict, dataclass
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


@dataclass
class ScheduleParameters:
    """Ranges the schedule is drawn from (seconds of sim time after the trial starts).

    The secondary task starts uniformly in [secondary_earliest, secondary_latest]; the
    noise period starts noise_offset_min to noise_offset_max after it (uniformly), early
    enough that it ends inside the secondary window when that is long enough, so the two
    overlap while the robot is still on the leg it was driving when the task began.
    """

    secondary_earliest: float = 35.0
    secondary_latest: float = 110.0
    secondary_duration: float = 60.0
    noise_period: float = 15.0
    noise_offset_min: float = 3.0
    noise_offset_max: float = 12.0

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
        return self


@dataclass
class TrialSchedule:
    """When each degradation window is due, in seconds of sim time after the trial start."""

    seed: int
    secondary_start: float
    secondary_duration: float
    noise_start: float
    noise_period: float

    def to_yaml(self):
        """The schedule as YAML, as recorded in caa_mi_msgs/TrialInfo."""
        return yaml.safe_dump(asdict(self), sort_keys=True)

    @classmethod
    def from_yaml(cls, text):
        """The schedule of ``to_yaml``'s text; ValueError naming what is missing or wrong."""
        try:
            plan = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise ValueError("the schedule is not YAML: %s" % error) from None
        if not isinstance(plan, dict):
            raise ValueError("the schedule must be a mapping with secondary_start, "
                             "secondary_duration, noise_start and noise_period")
        values = {"seed": plan.get("seed", 0)}
        for key in ("secondary_start", "secondary_duration", "noise_start", "noise_period"):
            value = plan.get(key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or value < 0:
                raise ValueError("schedule: %s = %r must be a number of s >= 0" % (key, value))
            values[key] = float(value)
        return cls(**values)


def draw_schedule(seed, parameters=None):
    """Draw the trial's schedule from ``seed``; the same seed gives the same schedule."""
    p = (parameters or ScheduleParameters()).validate()
    rng = random.Random("schedule-%d" % int(seed))
    secondary_start = rng.uniform(p.secondary_earliest, p.secondary_latest)
    # Ending inside the secondary window where it fits; always starting inside it.
    latest = min(p.noise_offset_max, max(p.noise_offset_min,
                                         p.secondary_duration - p.noise_period))
    offset = rng.uniform(p.noise_offset_min, latest)
    return TrialSchedule(seed=int(seed), secondary_start=round(secondary_start, 3),
                         secondary_duration=p.secondary_duration,
                         noise_start=round(secondary_start + offset, 3),
                         noise_period=p.noise_period)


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
