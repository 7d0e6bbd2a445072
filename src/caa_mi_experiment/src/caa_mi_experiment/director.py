"""The trial director's logic, free of ROS: when a trial starts, when its degradations fire,
when it ends. The node (caa_mi_experiment.ros.director_node) feeds it what it observes and
turns the events it returns into messages.

A trial goes through four named states (DirectorState): it waits for the robot's stack to
be up (every component seen at least once), then for the start (the start delay, and the
experimenter's trial/start where asked), runs, and ends once with one outcome. While it
runs, the secondary task starts when it is due and the robot is on a leg (away from every
waypoint with ~secondary_min_leg of the leg ahead). Nested and partial laser-noise windows
keep their drawn offsets from the secondary task's actual start, so they overlap it as
drawn (a window drawn to lead the task across its start fires first, and the task follows
it by the drawn lead); independent windows fire at their drawn times, area windows when the
robot first enters their region.
"""
import enum
import math
from dataclasses import dataclass
from typing import List, Optional

from caa_mi.csv_io import check_participant_id
from caa_mi.validation import require_at_least, require_positive
from caa_mi_experiment.trial import (AREA, CAA_MI, COMPLETED, INDEPENDENT, INTERRUPTED,
                                     LASER_NOISE_START, OPERATOR_HUMAN, OPERATOR_SIMULATED,
                                     SECONDARY_TASK_START,
                                     SESSION_BASELINE, SESSION_TRIAL, TIMED_OUT, TRIAL_END,
                                     TRIAL_START, WAYPOINT_VISITED, WaypointsError,
                                     WaypointTracker, area_entered, read_waypoints)

#: What the director waits to see before a session can start.
TRIAL_STACK = frozenset({"simulation", "mixer", "navigation", "controller", "secondary_task"})
BASELINE_STACK = frozenset({"secondary_task"})


@dataclass
class DirectorParameters:
    """The director's own parameters, defaults as in config/director.yaml."""

    participant: str = "1"
    controller: str = CAA_MI
    operator: str = OPERATOR_SIMULATED
    session: str = SESSION_TRIAL  # trial, or baseline: the secondary task only, no robot
    seed: int = 1
    world: str = ""               # a YAML with the waypoints list (a trial needs one)
    participant_file: str = ""    # the simulated operator's participant.yaml, recorded in info
    waypoint_count: int = 0       # visit the first N waypoints; 0: all of them
    waypoint_radius: float = 1.0  # m
    secondary_min_leg: float = 5.0  # m of the leg ahead for the secondary task to start
    timeout: float = 600.0        # s of sim time; 0: none
    start_delay: float = 2.0      # s of sim time between everything up and trial_start
    degradations: bool = True     # false: no laser noise and no secondary task
    experimenter_degradations: bool = False  # the schedule is the experimenter's to fire
    start_on_request: bool = False  # trial_start waits for trial/start (the console's)
    rate: float = 10.0            # Hz of the director's checks
    status_rate: float = 1.0      # Hz of trial/status

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("waypoint_radius", "rate", "status_rate"))
        require_at_least(self, ("secondary_min_leg", "waypoint_count", "timeout",
                                "start_delay"), 0)
        if self.session not in (SESSION_TRIAL, SESSION_BASELINE):
            raise ValueError("parameter session = %r: use %s or %s"
                             % (self.session, SESSION_TRIAL, SESSION_BASELINE))
        if self.operator not in (OPERATOR_SIMULATED, OPERATOR_HUMAN):
            raise ValueError("parameter operator = %r: use %s or %s"
                             % (self.operator, OPERATOR_SIMULATED, OPERATOR_HUMAN))
        try:
            check_participant_id(self.participant)
        except ValueError as error:
            raise ValueError("parameter participant: %s" % error) from None
        return self


def trial_waypoints(p, marker=""):
    """The waypoints a session of DirectorParameters ``p`` visits, (name, x, y) in order:
    the first ``p.waypoint_count`` (0: all) of ``p.world``'s, none for a baseline. Raises
    ValueError naming the parameter (as ``<marker>world``, e.g. ``~world``) and what is
    wrong."""
    if p.session != SESSION_TRIAL:
        return []
    if not p.world:
        raise ValueError("parameter %sworld is empty: set it to a YAML file with the waypoints "
                         "list (a world of caa_mi_sim's worlds/, or the lab's own site)" % marker)
    try:
        every_waypoint = read_waypoints(p.world)
    except WaypointsError as error:
        raise ValueError("parameter %sworld: %s" % (marker, error)) from None
    if p.waypoint_count > len(every_waypoint):
        raise ValueError("parameter %swaypoint_count = %d but the world has %d waypoints (%s)"
                         % (marker, p.waypoint_count, len(every_waypoint), p.world))
    return every_waypoint[:p.waypoint_count or None]


def trial_info(p, schedule, waypoints, marker=""):
    """caa_mi_msgs/TrialInfo's fields for a session of DirectorParameters ``p``, its drawn
    ``schedule`` and ``waypoints`` (trial_waypoints'), the participant file's text included.
    Raises ValueError naming the parameter (``<marker>participant_file``) when that file
    cannot be read."""
    participant_yaml = ""
    if p.participant_file:
        try:
            with open(p.participant_file, encoding="utf-8") as stream:
                participant_yaml = stream.read()
        except OSError as error:
            raise ValueError("parameter %sparticipant_file: %s: %s"
                             % (marker, p.participant_file, error.strerror)) from None
    return dict(participant=p.participant, controller=p.controller, seed=p.seed,
                operator=p.operator, world=p.world,
                waypoints=[name for name, _x, _y in waypoints],
                waypoint_radius=p.waypoint_radius, timeout=p.timeout,
                schedule_yaml=schedule.to_yaml() if p.degradations else "",
                participant_yaml=participant_yaml)


class DirectorState(enum.Enum):
    """Where a session is."""

    WAITING_FOR_STACK = "waiting for the stack"
    WAITING_FOR_START = "waiting for the start"
    RUNNING = "running"
    FINISHED = "finished"


@dataclass(frozen=True)
class DirectorEvent:
    """One of the trial's events (the names of caa_mi_experiment.trial): the node publishes
    it on trial/events and does what it stands for (the secondary task's start, the noise's
    trigger, trial/info at the start, the node's exit at the end)."""

    name: str
    detail: str = ""


@dataclass(frozen=True)
class Progress:
    """The trial's progress at one moment (trial/status)."""

    elapsed: float
    waypoints_visited: int
    waypoints_total: int
    next_waypoint: str
    done: bool
    outcome: str


class Director:
    """One session from start to end. Times are seconds of the (sim) clock.

    parameters: DirectorParameters; schedule: the drawn TrialSchedule; waypoints: (name, x,
    y) in visiting order (none for a baseline).
    """

    def __init__(self, parameters, schedule, waypoints):
        self.p = parameters
        self.schedule = schedule
        self.tracker = WaypointTracker(waypoints, parameters.waypoint_radius)
        self.state = DirectorState.WAITING_FOR_STACK
        self.start: Optional[float] = None  # the clock at trial_start
        self.outcome = ""
        self.start_requested = not parameters.start_on_request
        self._needed = TRIAL_STACK if parameters.session == SESSION_TRIAL else BASELINE_STACK
        self._seen = set()
        self._ready_at: Optional[float] = None
        self._pose = None
        self._secondary_started_at: Optional[float] = None  # elapsed s; None: not yet
        # Elapsed s at which the secondary task starts, once decided (it may follow a
        # leading noise window); the noise windows fired so far, by index.
        self._secondary_due_at: Optional[float] = None
        self._noise_fired = set()
        self._secondary_active = False

    # What the node observes.

    def saw(self, component):
        """A component of the stack ("simulation", "mixer", ...) was heard from."""
        self._seen.add(component)

    @property
    def missing(self):
        """The components not heard from yet, sorted."""
        return sorted(self._needed - self._seen)

    def request_start(self):
        """The experimenter's trial/start; True when it was needed (before the start)."""
        if self.state in (DirectorState.RUNNING, DirectorState.FINISHED) or \
                self.start_requested:
            return False
        self.start_requested = True
        return True

    def request_stop(self, now) -> List[DirectorEvent]:
        """The experimenter's trial/stop: ends a running trial as interrupted."""
        if self.state is not DirectorState.RUNNING:
            return []
        return self._finish(INTERRUPTED)

    def pose(self, x, y, stamp) -> List[DirectorEvent]:
        """The robot's ground-truth position at ``stamp``: a waypoint may be visited."""
        self.saw("simulation")
        self._pose = (x, y)
        if self.state is not DirectorState.RUNNING:
            return []
        reached = self.tracker.update(x, y, stamp - self.start)
        return [DirectorEvent(WAYPOINT_VISITED, reached)] if reached else []

    def secondary_active(self, active) -> List[DirectorEvent]:
        """secondary_task/active: a baseline session ends when its task does."""
        self.saw("secondary_task")
        ended = self._secondary_active and not active
        self._secondary_active = bool(active)
        if ended and self.p.session == SESSION_BASELINE and \
                self.state is DirectorState.RUNNING:
            return self._finish(COMPLETED)
        return []

    # The clock.

    def tick(self, now) -> List[DirectorEvent]:
        """The director's periodic check at ``now``."""
        if self.state is DirectorState.FINISHED:
            return []
        if self.state is not DirectorState.RUNNING:
            return self._wait_for_start(now)
        elapsed = now - self.start
        events = []
        if self._pose is not None and self.p.degradations and \
                not self.p.experimenter_degradations:
            events += self._degrade(elapsed)
        if self.p.session == SESSION_TRIAL and self.tracker.done:
            events += self._finish(COMPLETED)
        elif self.p.timeout and elapsed >= self.p.timeout:
            events += self._finish(TIMED_OUT)
        return events

    def shutdown(self) -> List[DirectorEvent]:
        """The node goes down: a running trial ends as interrupted."""
        if self.state is not DirectorState.RUNNING:
            return []
        return self._finish(INTERRUPTED)

    def progress(self, now) -> Progress:
        """trial/status at ``now`` (once started)."""
        next_waypoint = self.tracker.next_waypoint
        return Progress(elapsed=now - self.start, waypoints_visited=len(self.tracker.visited),
                        waypoints_total=len(self.tracker.waypoints),
                        next_waypoint=next_waypoint[0] if next_waypoint else "",
                        done=self.state is DirectorState.FINISHED, outcome=self.outcome)

    # The rules.

    def _wait_for_start(self, now):
        if self.missing:
            self.state = DirectorState.WAITING_FOR_STACK
            self._ready_at = None
            return []
        if self._ready_at is None:
            self.state = DirectorState.WAITING_FOR_START
            self._ready_at = now
        if now - self._ready_at < self.p.start_delay or not self.start_requested:
            return []
        self.state = DirectorState.RUNNING
        self.start = now
        events = [DirectorEvent(TRIAL_START, "participant %s, controller %s, seed %d"
                                % (self.p.participant, self.p.controller, self.p.seed))]
        if self.p.session == SESSION_BASELINE:
            events.append(self._start_secondary(0.0))
        return events

    def _on_a_leg(self):
        """True while the robot is away from every waypoint with a leg ahead of it."""
        target = self.tracker.next_waypoint
        x, y = self._pose
        return (target is not None and not self.tracker.near_any(x, y)
                and math.hypot(target[1] - x, target[2] - y) >= self.p.secondary_min_leg)

    def _degrade(self, elapsed):
        s = self.schedule
        events = []
        tied = s.overlap not in (INDEPENDENT, AREA)
        offsets = s.noise_offsets() if tied else []
        lead = max([0.0] + [-offset for offset in offsets])
        if self._secondary_due_at is None and elapsed >= s.secondary_start - lead \
                and self._on_a_leg():
            self._secondary_due_at = elapsed + lead
        due = self._secondary_due_at
        if self._secondary_started_at is None and due is not None and elapsed >= due:
            events.append(self._start_secondary(elapsed))
        for k in range(s.noise_windows):
            if k in self._noise_fired:
                continue
            if tied:
                fire = due is not None and elapsed >= due + offsets[k]
            elif s.overlap == INDEPENDENT:
                fire = elapsed >= s.noise_starts[k]
            else:
                target = self.tracker.next_waypoint
                fire = area_entered(s.noise_areas[k], self._pose[0], self._pose[1],
                                    None if target is None else target[1:])
            if fire:
                self._noise_fired.add(k)
                events.append(DirectorEvent(LASER_NOISE_START, "%.0f s, window %d of %d" % (
                    s.noise_period, k + 1, s.noise_windows)))
        return events

    def _start_secondary(self, elapsed):
        self._secondary_started_at = elapsed
        return DirectorEvent(SECONDARY_TASK_START, "%.0f s" % self.schedule.secondary_duration)

    def _finish(self, outcome):
        self.state = DirectorState.FINISHED
        self.outcome = outcome
        return [DirectorEvent(TRIAL_END, outcome)]
