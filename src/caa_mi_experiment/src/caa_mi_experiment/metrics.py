"""The metrics of one trial, computed from its bag.

:func:`compute_metrics` is a pure computation from plain time series (a
caa_mi_experiment.trial_bag.TrialRecord, which that module's read_trial_bag fills from a
bag), so it is tested without ROS and analyses a simulated and a human trial alike.

Conventions of every metric (see :data:`METRIC_KEYS` and :func:`compute_metrics`):

* The trial runs from its ``trial_start`` event to its ``trial_end`` event. A bag without
  ``trial_end`` (the run was killed) ends at its last message, with outcome
  ``interrupted``; "during the trial" means ``start <= t <= end``.
* Instants (window edges) are seconds after ``trial_start``; durations are seconds. Times
  are sim time, as every message is stamped; floats are rounded to microseconds.
* Each time series is sample-and-hold: a value holds until the next one.
"""
import bisect
import math

from caa_mi.availability import AvailabilityState
from caa_mi.loa import Initiator, Level
from caa_mi.signals import SamplerTimeouts
from caa_mi_experiment.metric_registry import TRIAL_METRICS
from caa_mi_experiment.secondary_task import EventType
from caa_mi_experiment.trial import (BASELINE, COMPLETED, INTERRUPTED, OPERATOR_SIMULATED,
                                     TIMED_OUT, TRIAL_END, TRIAL_START, WAYPOINT_VISITED,
                                     TrialSchedule, WaypointTracker)
from caa_mi_experiment.trial_bag import (AvailabilitySample, CollisionCount, DiagnosticsSample,
                                         Event, GoalActivity, LoaChange, NoiseSample, Position,
                                         SecondaryEvent, TeleopCommand)

#: A ground-truth step longer than this (m) in one sample is a pose reset, not motion.
MAX_PATH_STEP_M = 1.0

#: An availability sample older than this (s) reads as unknown, as the controller reads it.
AVAILABILITY_TIMEOUT_S = SamplerTimeouts().availability_timeout

#: A controller trial whose controller ticked slower than this (Hz of sim time; its rate is
#: 5 Hz) starved: a node fell behind, and the trial does not show the controller.
STARVED_TICK_RATE_HZ = 4.9

#: A simulated trial whose robot's navigation or expert sent fewer commands than this a
#: second of sim time while its goal was active starved too: the robot drove on commands
#: made for where it had been. 80% of their controller_frequency (5 Hz,
#: caa_mi_sim/config/move_base.yaml): flat out on 2 cores the robot's navigation kept
#: 2.9-3.7 Hz and its trials took 19% longer than at real-time factor 1; at factor 3 it kept
#: 4.7-5.0 Hz over whole trials, whose times agreed with factor 1's, and 4.2 Hz over one
#: short trial in a loaded CI run (90% had flagged that one).
STARVED_NAVIGATION_RATE_HZ = 4.0

#: s of active goal below which a navigation's command rate is not judged (too few commands).
MIN_ACTIVE_GOAL_S = 5.0

#: A teleop command older than this (s) reads as none (the teleop node publishes at 20 Hz).
TELEOP_TIMEOUT_S = 0.5

#: The situations an AI switch is counted under, in the order they are tried: the first that
#: holds at the switch is its own (see :func:`ai_switch_situation`).
AI_SWITCH_SITUATIONS = ("in_noise", "operator_away", "operator_driving", "hands_off")

OUTCOMES = (COMPLETED, TIMED_OUT, INTERRUPTED)

#: Seconds a sample may follow the trial's end and still count as in it: the director keeps
#: time as float seconds, and rospy.Time.from_sec truncates to the nanosecond below, so its
#: trial_end can be stamped 1 ns before the pose that reached the last waypoint.
STAMP_SLACK_S = 1e-6

#: The keys of the metrics dict, in output order (the registry's).
METRIC_KEYS = tuple(m.name for m in TRIAL_METRICS)



def trial_window(record):
    """Return (start, end, outcome, ended) of the trial in ``record``.

    start: the first trial_start event, else the info's stamp, else the bag's start.
    end: the first trial_end event at or after start, whose detail is the outcome (an
    unknown detail counts as interrupted); without one (ended False) the bag's last message
    and outcome interrupted. end is never before start.
    """
    events = sorted((Event(*e) for e in record.events), key=lambda e: e.t)
    starts = [e.t for e in events if e.name == TRIAL_START]
    if starts:
        start = starts[0]
    elif record.info_time is not None:
        start = record.info_time
    else:
        start = record.start_time
    for e in events:
        if e.name == TRIAL_END and e.t >= start:
            outcome = e.detail if e.detail in OUTCOMES else INTERRUPTED
            return start, e.t, outcome, True
    return start, max(start, record.end_time), INTERRUPTED, False


def _during(samples, start, end):
    return [s for s in samples if start - STAMP_SLACK_S <= s[0] <= end + STAMP_SLACK_S]


def _held_durations(changes, start, end, initial=None, max_hold=math.inf):
    """Seconds each value held in [start, end] of a sample-and-hold series.

    changes: (t, value) sorted by t. Before the first change the value is ``initial``
    (None: counted nowhere); a value holds until the next change, or for max_hold at most.
    """
    totals = {}

    def add(value, a, b):
        a, b = max(a, start), min(b, end)
        if value is not None and b > a:
            totals[value] = totals.get(value, 0.0) + (b - a)

    if changes:
        add(initial, -math.inf, changes[0][0])
    else:
        add(initial, -math.inf, math.inf)
    for i, (t, value) in enumerate(changes):
        following = changes[i + 1][0] if i + 1 < len(changes) else math.inf
        add(value, t, min(following, t + max_hold))
    return totals


def _latest(samples, t):
    """The latest of ``samples`` (sorted by t) at or before t, or None."""
    latest = None
    for s in samples:
        if s.t > t:
            break
        latest = s
    return latest


def _availability_at(samples, t, timeout):
    """The latest availability state at t, or UNKNOWN when none is younger than timeout."""
    latest = _latest(samples, t)
    if latest is None or t - latest.t > timeout:
        return AvailabilityState.UNKNOWN
    return latest.state


def ai_switch_situation(change, noise, availability, teleop):
    """The situation one AI switch (a LoaChange) was made in: the first of
    :data:`AI_SWITCH_SITUATIONS` that holds at it. in_noise: the laser noise was active;
    operator_away: the operator's availability was UNAVAILABLE (as :func:`_availability_at`
    reads it); operator_driving: the switch left teleop while the operator's stick asked
    for motion (a teleop command other than zero, at most :data:`TELEOP_TIMEOUT_S` old);
    hands_off: none of these. The series are sorted by t."""
    sample = _latest(noise, change.t)
    if sample is not None and sample.active:
        return "in_noise"
    if (_availability_at(availability, change.t, AVAILABILITY_TIMEOUT_S)
            == AvailabilityState.UNAVAILABLE):
        return "operator_away"
    command = _latest(teleop, change.t)
    if (change.previous == Level.TELEOP and command is not None
            and change.t - command.t <= TELEOP_TIMEOUT_S
            and (command.linear != 0.0 or command.angular != 0.0)):
        return "operator_driving"
    return "hands_off"


def _longest_silence(times, start, end):
    """The longest time (s) in [start, end] without a message, of a publisher alive at both
    ends of it: from start (or the last message before it) to each message during the
    trial, and between them; the silence after the last message is not counted (the
    publisher may have ended). None without a message during the trial."""
    inside = [t for t in times if start <= t <= end]
    if not inside:
        return None
    before = [t for t in times if t < start]
    previous = before[-1] if before else start
    longest = 0.0
    for t in inside:
        longest = max(longest, t - max(previous, start))
        previous = t
    return longest


def _command_rate(status, commands, start, end):
    """A navigation's velocity commands per second of sim time while it had an active goal,
    within [start, end]: each status sample showing an active goal holds until the next
    (a node that stops publishing both is caught in that span). None with under
    MIN_ACTIVE_GOAL_S of active goal, as without its topics."""
    spans = [(max(a.t, start), min(b.t, end)) for a, b in zip(status, status[1:]) if a.active]
    spans = [(lo, hi) for lo, hi in spans if hi > lo]
    active = sum(hi - lo for lo, hi in spans)
    if active < MIN_ACTIVE_GOAL_S:
        return None
    times = sorted(commands)
    sent = sum(bisect.bisect_left(times, hi) - bisect.bisect_left(times, lo) for lo, hi in spans)
    return sent / active


def _windows(edges, start, end):
    """[[on, off], ...] relative to start from (t, on) edges sorted by t.

    Repeated values are not edges. A window that had not closed by the trial's end has off
    None; windows that close before the trial or open after it are left out.
    """
    windows, opened = [], None
    for t, on in edges:
        if t > end:
            break
        if on and opened is None:
            opened = t
        elif not on and opened is not None:
            if t >= start:
                windows.append([opened - start, t - start])
            opened = None
    if opened is not None:
        windows.append([opened - start, None])
    return windows


def _path_length(positions):
    length = 0.0
    for a, b in zip(positions, positions[1:]):
        step = math.hypot(b.x - a.x, b.y - a.y)
        if step <= MAX_PATH_STEP_M:
            length += step
    return length


def _collision_increase(counts, start, end):
    """Collisions counted during the trial from a cumulative counter.

    The baseline is the latest count at or before start (0 when none: the counter starts at
    0). A drop in the counter (the simulator restarted) starts a new count rather than
    subtracting from the total.
    """
    previous = 0
    for c in counts:
        if c.t > start:
            break
        previous = c.count
    total = 0
    for c in counts:
        if start < c.t <= end:
            total += max(0, c.count - previous)
            previous = c.count
    return total


def _round(value):
    return round(value, 6) if isinstance(value, float) else value


def protocol_metrics(schedule_yaml):
    """The protocol a trial ran under, from its info's schedule: {protocol_overlap,
    protocol_noise_windows, protocol_noise_period, protocol_secondary_duration,
    protocol_max_rotation}, each None when the bag has no readable schedule."""
    try:
        schedule = TrialSchedule.from_yaml(schedule_yaml) if schedule_yaml else None
    except ValueError:
        schedule = None
    fields = ("overlap", "noise_windows", "noise_period", "secondary_duration", "max_rotation")
    return {"protocol_" + name: None if schedule is None else getattr(schedule, name)
            for name in fields}


def compute_metrics(record):
    """Compute the metrics of one trial from its :class:`TrialRecord`.

    Returns a JSON-serialisable dict with exactly :data:`METRIC_KEYS`; what each one
    measures is its ``meaning`` in caa_mi_experiment.metric_registry.TRIAL_METRICS (the
    docs' table shows them all). The trial's window is :func:`trial_window`'s; a sample
    holds until the next (an availability sample for :data:`AVAILABILITY_TIMEOUT_S` at
    most, as the controller reads it); a ground-truth step over :data:`MAX_PATH_STEP_M` is
    a pose reset, not distance driven.
    """
    start, end, outcome, _ended = trial_window(record)
    duration = end - start

    def ordered(samples, kind):
        return sorted((kind(*s) for s in samples), key=lambda s: s.t)

    events = ordered(record.events, Event)
    loa = ordered(record.loa, LoaChange)
    availability = ordered(record.availability, AvailabilitySample)
    diagnostics = ordered(record.diagnostics, DiagnosticsSample)
    noise = ordered(record.noise, NoiseSample)
    secondary = ordered(record.secondary, SecondaryEvent)
    positions = ordered(record.positions, Position)
    collisions = ordered(record.collisions, CollisionCount)
    teleop = ordered(record.teleop, TeleopCommand)

    switches = [c for c in _during(loa, start, end) if c.level != c.previous]
    by_initiator = {i: sum(c.initiator == i for c in switches) for i in Initiator}
    ai_switches = [c for c in switches if c.initiator == Initiator.AI]
    ai_to_teleop = [c for c in ai_switches if c.level == Level.TELEOP]
    situations = {s: 0 for s in AI_SWITCH_SITUATIONS}
    for c in ai_switches:
        situations[ai_switch_situation(c, noise, availability, teleop)] += 1
    if not teleop:
        # A bag without the teleop node's commands cannot tell driving from hands off.
        situations["operator_driving"] = situations["hands_off"] = None
    ai_to_teleop_unavailable = [
        c for c in ai_to_teleop
        if _availability_at(availability, c.t, AVAILABILITY_TIMEOUT_S)
        == AvailabilityState.UNAVAILABLE]

    levels = _held_durations([(c.t, c.level) for c in loa], start, end,
                             initial=loa[0].previous if loa else None)
    states = _held_durations([(s.t, s.state) for s in availability], start, end,
                             max_hold=AVAILABILITY_TIMEOUT_S)

    if record.waypoints:
        tracker = WaypointTracker(record.waypoints, record.waypoint_radius)
        for p in _during(positions, start, end):
            tracker.update(p.x, p.y, p.t)
        visited = len(tracker.visited)
    else:
        # Names without positions: what was visited cannot be recomputed.
        visited = None if record.waypoint_names else 0

    in_trial = _during(secondary, start, end)
    answers = [s for s in in_trial if s.type == EventType.ANSWER]
    correct = sum(bool(s.correct) for s in answers)

    secondary_edges = [(s.t, s.type == EventType.START) for s in secondary
                       if s.type in (EventType.START, EventType.END)]
    ticks = sum(start <= d.t < end for d in diagnostics)
    tick_rate = ticks / duration if duration > 0 else None
    availability_age = _longest_silence([s.t for s in availability], start, end)
    navigation_rate = _command_rate(ordered(record.navigation_status, GoalActivity),
                                    record.navigation_commands, start, end)
    expert_rate = _command_rate(ordered(record.expert_status, GoalActivity),
                                record.expert_commands, start, end)
    # A baseline session has no controller, and a bag without the controller's diagnostics
    # cannot say its rate; any other trial must show the controller kept it. The
    # navigations' rates are judged in simulated trials only: on a lab's robot the time is
    # real, its move_base's rate is what the participant saw (and its own setting).
    slow_navigation = record.operator == OPERATOR_SIMULATED and any(
        rate is not None and rate < STARVED_NAVIGATION_RATE_HZ
        for rate in (navigation_rate, expert_rate))
    starved = ((record.controller != BASELINE and bool(diagnostics)
                and (tick_rate is None or tick_rate < STARVED_TICK_RATE_HZ))
               or (availability_age is not None and availability_age > AVAILABILITY_TIMEOUT_S)
               or slow_navigation)

    metrics = {
        "participant": record.participant,
        "controller": record.controller,
        "seed": int(record.seed),
        "operator": record.operator,
        "outcome": outcome,
        # Complete: the bag holds the whole trial, to its end (a timed-out trial ran to its
        # end too); false for an interrupted one, whose metrics cover only what was run.
        "complete": outcome in (COMPLETED, TIMED_OUT),
        "timed_out": outcome == TIMED_OUT,
        "completion_time_s": duration,
        "waypoints_total": len(record.waypoint_names),
        "waypoints_visited": visited,
        "waypoints_visited_events": sum(e.name == WAYPOINT_VISITED
                                        for e in _during(events, start, end)),
        "loa_switches": len(switches),
        "operator_switches": by_initiator[Initiator.OPERATOR],
        "ai_switches": by_initiator[Initiator.AI],
        "system_switches": by_initiator[Initiator.SYSTEM],
        "ai_switches_to_teleop_unavailable": len(ai_to_teleop_unavailable),
        "ai_switches_to_teleop": len(ai_to_teleop),
        "ai_switches_to_autonomy": sum(c.level == Level.AUTONOMY for c in ai_switches),
        "ai_switches_in_noise": situations["in_noise"],
        "ai_switches_operator_away": situations["operator_away"],
        "ai_switches_operator_driving": situations["operator_driving"],
        "ai_switches_hands_off": situations["hands_off"],
        "time_stop_s": levels.get(Level.STOP, 0.0),
        "time_teleop_s": levels.get(Level.TELEOP, 0.0),
        "time_autonomy_s": levels.get(Level.AUTONOMY, 0.0),
        "collisions": _collision_increase(collisions, start, end),
        "path_length_m": _path_length(_during(positions, start, end)),
        "secondary_answers": len(answers),
        "secondary_correct": correct,
        "secondary_missed": sum(s.type == EventType.MISSED for s in in_trial),
        "secondary_accuracy": correct / len(answers) if answers else None,
        "time_unavailable_s": states.get(AvailabilityState.UNAVAILABLE, 0.0),
        "noise_windows": _windows([(s.t, bool(s.active)) for s in noise], start, end),
        "secondary_windows": _windows(secondary_edges, start, end),
        "controller_tick_rate_hz": tick_rate,
        "availability_max_age_s": availability_age,
        "navigation_rate_hz": navigation_rate,
        "expert_rate_hz": expert_rate,
        "starved": starved,
    }
    metrics.update(protocol_metrics(record.schedule_yaml))
    for key in ("noise_windows", "secondary_windows"):
        metrics[key] = [[_round(a), _round(b)] for a, b in metrics[key]]
    return {key: _round(metrics[key]) for key in METRIC_KEYS}


