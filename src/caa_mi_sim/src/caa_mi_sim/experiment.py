"""The experiment's design: which trials, in what order, with which seed, and where.

Pure (no rospy, no Dask): :mod:`caa_mi_sim.run_experiment` runs what this module plans.

The design, as the paper's within-subjects experiment:

* Every participant i = 1..N runs one trial per controller, MI and CAA-MI.
* Counterbalancing: odd participants run MI first, even participants CAA-MI first, so with
  an even N each order is run by half of the participants. The order (1 or 2) is each
  trial's position among the participant's two trials and goes into trials.csv, where an
  order effect can be checked. (A simulated operator has no learning or fatigue, so here
  the order cannot change a result; the design keeps it so that simulated and human
  experiments are analysed alike.)
* One secondary-task-only baseline session per participant (no robot), before the two
  trials as in the paper; it has no order among the conditions (None).
* Seeds: seed = base_seed * 1000 + i, the same for a participant's baseline and both
  trials, so both controllers face the same schedule (laser-noise periods, secondary-task
  questions) and the same operator's choices: a paired comparison, where the controller
  is the only difference. Participants are therefore at most 999 per base seed.
* Replicates (``--replicates K``): every session of a participant runs K times, replicate
  r with seed base_seed * 1000 + i + REPLICATE_SEED_STRIDE * (r - 1), so each replicate
  draws its own schedule and choices for the same person (replicate 1's seed is the one
  above), and both controllers of a replicate still share one. The analysis pairs each
  participant's means over the replicates.
* Output: OUT/trials/p{i:02d}_{controller} (the baseline: p{i:02d}_baseline; replicate r
  from 2 on: p{i:02d}_{controller}_r{r}). A sweep
  (``--vary NAME=V1,V2``) runs the whole design once per value, into
  OUT/vary_{NAME}_{VALUE}/trials/...

Resumption: a planned trial whose directory holds a metrics.json with ``complete`` true
(it ran to its end, completed or timed out) is done and is skipped; a missing,
unreadable or incomplete (interrupted) one is run again. A metrics.json of another
participant, controller or seed than planned is an error, never overwritten: the
directory belongs to another design.
"""
import json
import math
import os
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Callable, Optional, Tuple

from caa_mi_experiment.trial import (BASELINE, CAA_MI, COMPLETED, INTERRUPTED, MI, OVERLAPS,
                                     TIMED_OUT, ScheduleParameters, draw_schedule,
                                     read_waypoints)
from caa_mi_sim.world import default_world_path

@dataclass(frozen=True)
class Variable:
    """A trial parameter a sweep or a protocol may vary: run_trial's option, what its values
    are (in words, for the errors) and how one is read from text (ValueError if bad)."""
    option: str
    values: str
    parse: Callable[[str], object]


def _seconds(text):
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise ValueError("not > 0")
    return value


def _count(text):
    value = int(text)
    if value < 1:
        raise ValueError("not >= 1")
    return value


def _overlap(text):
    if text not in OVERLAPS:
        raise ValueError("not one of %s" % ", ".join(OVERLAPS))
    return text


def _degrees(text):
    value = float(text)
    if not 0 <= value <= 360:
        raise ValueError("not in [0, 360]")
    return value


#: Parameters a sweep (run_experiment --vary) or a protocol (plan_study --vary) may vary.
VARIABLES = OrderedDict([
    ("secondary_duration", Variable("--secondary-duration", "seconds > 0", _seconds)),
    ("noise_period", Variable("--noise-period", "seconds > 0", _seconds)),
    ("noise_windows", Variable("--noise-windows", "whole numbers >= 1", _count)),
    ("overlap", Variable("--overlap", "one of %s" % ", ".join(OVERLAPS), _overlap)),
    ("max_rotation", Variable("--max-rotation", "degrees in [0, 360]", _degrees)),
])

def schedule_error(waypoints=0, **schedule):
    """Why a trial's protocol cannot be laid out, or None: ``schedule`` is
    ScheduleParameters' values (the others at their defaults) and ``waypoints`` the trial's
    first N waypoints of the shipped arena (0: all). The director would refuse the same
    protocol, but only once every trial of an experiment had started."""
    try:
        route = read_waypoints(default_world_path())
        if waypoints > len(route):
            return "--waypoints %d: the arena has %d waypoints" % (waypoints, len(route))
        draw_schedule(0, ScheduleParameters(**schedule), route[:waypoints or None])
    except ValueError as error:
        return str(error)
    return None


def check_sweep_schedules(sweep, waypoints=0):
    """Raise ExperimentError naming the first value of ``sweep`` (a Sweep, or None: the
    default protocol) whose protocol cannot be laid out."""
    for value in sweep.values if sweep else (None,):
        schedule = {sweep.name: value} if sweep else {}
        error = schedule_error(waypoints, **schedule)
        if error:
            where = "--vary %s=%s" % (sweep.name, format_value(value)) if sweep else \
                "the default protocol"
            raise ExperimentError("%s cannot be laid out: %s" % (where, error))


#: Participants per base seed: the seed is base_seed * 1000 + participant.
MAX_PARTICIPANTS = 999
#: How far apart the seeds of a participant's replicates are: above every seed of base
#: seeds up to MAX_BASE_SEED, so no replicate shares a seed with another participant's.
REPLICATE_SEED_STRIDE = 1000000
MAX_BASE_SEED = REPLICATE_SEED_STRIDE // 1000 - 1
#: Replicates of each session at most.
MAX_REPLICATES = 100

#: The file in OUT recording the settings that change a trial's result (see
#: :func:`check_settings`).
SETTINGS_FILE = "experiment.json"


class ExperimentError(ValueError):
    """A bad design, sweep or output directory; the message is one line for the user."""


def participant_seed(base_seed, participant, replicate=1):
    """The seed of every session of ``participant``'s ``replicate``: base_seed * 1000 +
    participant, plus REPLICATE_SEED_STRIDE for each replicate after the first."""
    return base_seed * 1000 + participant + REPLICATE_SEED_STRIDE * (replicate - 1)


def controller_order(participant):
    """The participant's two controllers in the order run: odd MI first, even CAA-MI."""
    return (MI, CAA_MI) if participant % 2 == 1 else (CAA_MI, MI)


def format_value(value):
    """A sweep value as written in directory names and tables: 30.0 -> "30", 7.5 -> "7.5",
    a name as it is."""
    return value if isinstance(value, str) else "%g" % value


@dataclass(frozen=True)
class Sweep:
    """One varied parameter (a key of :data:`VARIABLES`) and its values, in the given order."""
    name: str
    values: Tuple[object, ...]

    @property
    def option(self):
        """run_trial's option for this parameter."""
        return VARIABLES[self.name].option

    def directory(self, value):
        """The sub-directory of OUT that holds the design run with ``value``."""
        return "vary_%s_%s" % (self.name, format_value(value))


def parse_vary(text):
    """Parse ``NAME=V1,V2,...`` into a :class:`Sweep`; raise ExperimentError saying why not.

    NAME is one of :data:`VARIABLES`; each value one of its values, no value twice.
    """
    accepted = ", ".join(VARIABLES)
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep:
        raise ExperimentError("--vary %r: expected NAME=V1,V2,... with NAME one of %s"
                              % (text, accepted))
    if name not in VARIABLES:
        raise ExperimentError("--vary: unknown parameter %r; accepted: %s" % (name, accepted))
    variable = VARIABLES[name]
    parsed = []
    for item in values.split(","):
        item = item.strip()
        try:
            value = variable.parse(item)
        except ValueError:
            raise ExperimentError("--vary %s: %r is not one of its values (%s, "
                                  "comma-separated)" % (name, item, variable.values)) from None
        if any(format_value(value) == format_value(v) for v in parsed):
            raise ExperimentError("--vary %s: %s is given twice" % (name, item))
        parsed.append(value)
    return Sweep(name, tuple(parsed))


def trial_name(participant, controller, replicate=1):
    """A session's directory name: p01_mi, p01_caa_mi, p01_baseline; p01_mi_r2 for the
    second replicate."""
    name = "p%02d_%s" % (participant, controller)
    return name if replicate == 1 else "%s_r%d" % (name, replicate)


@dataclass(frozen=True)
class PlannedTrial:
    """One session of the design: a run_trial invocation with its own output directory.

    controller: mi, caa_mi or baseline. order: 1 or 2 among the participant's two
    controller trials, None for the baseline. out: the trial's directory (absolute when
    the design was given an absolute root). options: run_trial's options besides --out
    and --quiet, as (option, value) pairs. value: the sweep's value, None without a sweep.
    """
    participant: int
    controller: str
    order: Optional[int]
    seed: int
    out: str
    options: Tuple[Tuple[str, str], ...] = field(default=())
    value: Optional[float] = None
    group: str = ""
    replicate: int = 1

    @property
    def name(self):
        """p01_mi, p01_caa_mi, p01_baseline (p01_mi_r2: the second replicate)."""
        return trial_name(self.participant, self.controller, self.replicate)

    @property
    def key(self):
        """Unique within the design: the name, under the sweep's directory if any."""
        return "%s/%s" % (self.group, self.name) if self.group else self.name

    def run_trial_args(self):
        """run_trial's arguments for this session, without --out and --quiet."""
        if self.controller == BASELINE:
            args = ["--baseline"]
        else:
            args = ["--controller", self.controller]
        args += ["--participant", str(self.participant), "--seed", str(self.seed)]
        for option, value in self.options:
            args += [option, value]
        return args


# The options that do not apply to a secondary-task-only session (there is no robot, so
# no waypoints, trial timeout or laser noise; run_trial ignores them with --baseline). The
# secondary task's difficulty (--max-rotation) applies to both.
_ROBOT_ONLY = ("--timeout", "--waypoints", "--noise-period", "--noise-windows", "--overlap")


def design(participants, base_seed=1, out=".", baseline=True, trial_options=(), sweep=None,
           replicates=1):
    """The planned sessions, in the order to start them (see the module docstring).

    participants: N (1..999); base_seed 0..MAX_BASE_SEED; out: the experiment's directory;
    trial_options: (option, value) pairs for every run_trial (e.g. ("--timeout", "120"));
    sweep: a :class:`Sweep` or None; replicates: K (1..MAX_REPLICATES). Per value of the
    sweep, replicate by replicate, participant by participant: the baseline (unless
    baseline is false), then the two trials in the counterbalanced order.
    """
    if not isinstance(participants, int) or not 1 <= participants <= MAX_PARTICIPANTS:
        raise ExperimentError("--participants must be 1 to %d (the seed is base_seed*1000 + "
                              "participant), not %r" % (MAX_PARTICIPANTS, participants))
    if not isinstance(base_seed, int) or not 0 <= base_seed <= MAX_BASE_SEED:
        raise ExperimentError("--seed must be an integer 0 to %d (replicates' seeds lie above "
                              "every base seed's), not %r" % (MAX_BASE_SEED, base_seed))
    if not isinstance(replicates, int) or not 1 <= replicates <= MAX_REPLICATES:
        raise ExperimentError("--replicates must be 1 to %d, not %r"
                              % (MAX_REPLICATES, replicates))
    trial_options = tuple((str(o), str(v)) for o, v in trial_options)
    groups = [(None, "", ())] if sweep is None else [
        (value, sweep.directory(value), ((sweep.option, format_value(value)),))
        for value in sweep.values]
    plan = []
    for value, group, varied in groups:
        root = os.path.join(out, group, "trials") if group else os.path.join(out, "trials")
        for replicate in range(1, replicates + 1):
            for participant in range(1, participants + 1):
                seed = participant_seed(base_seed, participant, replicate)
                sessions = [(BASELINE, None)] if baseline else []
                sessions += [(c, position) for position, c in
                             enumerate(controller_order(participant), start=1)]
                for controller, order in sessions:
                    options = trial_options + varied
                    if controller == BASELINE:
                        options = tuple(o for o in options if o[0] not in _ROBOT_ONLY)
                    out_dir = os.path.join(root, trial_name(participant, controller,
                                                            replicate))
                    plan.append(PlannedTrial(participant, controller, order, seed, out_dir,
                                             options, value, group, replicate))
    return plan


def read_metrics(out):
    """The metrics.json of a trial directory as a dict, or None (absent or unreadable)."""
    try:
        with open(os.path.join(out, "metrics.json"), encoding="utf-8") as stream:
            metrics = json.load(stream)
    except (OSError, ValueError):
        return None
    return metrics if isinstance(metrics, dict) else None


def is_finished(metrics):
    """Whether a trial's metrics say it ran to its end (completed, or timed out) with every
    node keeping its rate (not starved): a trial to count, never to run again."""
    return (bool(metrics) and (metrics.get("complete") is True or metrics.get("timed_out") is True)
            and metrics.get("starved") is not True)


def starvation(metrics):
    """What a starved trial's metrics say fell behind, in words."""
    return ("the controller ticked at %s Hz of sim time, availability was silent for up to "
            "%s s, and the robot's navigation and the expert sent %s and %s commands a second, "
            "so a node fell behind"
            % (metrics.get("controller_tick_rate_hz"), metrics.get("availability_max_age_s"),
               metrics.get("navigation_rate_hz"), metrics.get("expert_rate_hz")))


def starved_reason(metrics):
    """Why a starved trial is a failed attempt, in words."""
    return ("the trial starved: %s on a loaded machine; it runs again (fewer --jobs or a "
            "lower --real-time-factor avoid it)" % starvation(metrics))


def _check_same_trial(trial, metrics):
    found = (str(metrics.get("participant")), str(metrics.get("controller")),
             str(metrics.get("seed")))
    planned = (str(trial.participant), trial.controller, str(trial.seed))
    if found != planned:
        raise ExperimentError(
            "%s holds a trial of participant %s, controller %s, seed %s, not the planned "
            "participant %s, controller %s, seed %s: use another --out (or the --seed it was "
            "run with)" % ((trial.out,) + found + planned))


def split_finished(plan):
    """Split the plan into (to run, finished): finished trials are skipped on a rerun.

    A trial is finished when its metrics.json says complete (or timed out); a missing,
    unreadable or incomplete one is to run (again). Raises ExperimentError when a
    directory holds another trial than planned.
    """
    todo, finished = [], []
    for trial in plan:
        metrics = read_metrics(trial.out)
        if metrics is not None:
            _check_same_trial(trial, metrics)
        (finished if is_finished(metrics) else todo).append(trial)
    return todo, finished


def check_settings(out, settings):
    """Refuse to resume OUT with other trial settings than it was started with.

    settings: a JSON-serialisable dict of what changes a trial's result (timeout,
    waypoints, base seed). When OUT/experiment.json exists and records other values, a
    finished trial there would be mixed with new ones run differently: ExperimentError.
    Settings that do not change a result (participants, jobs, the real-time factor, the
    sweep's values: each has its own directories) are not compared.
    """
    path = os.path.join(out, SETTINGS_FILE)
    try:
        with open(path, encoding="utf-8") as stream:
            recorded = json.load(stream).get("trial_settings", {})
    except FileNotFoundError:
        return
    except (OSError, ValueError, AttributeError) as error:
        raise ExperimentError("%s is unreadable (%s): delete it or use another --out"
                              % (path, error)) from None
    for key, value in settings.items():
        if key in recorded and recorded[key] != value:
            raise ExperimentError("%s was run with %s = %s, now %s: rerun with the same "
                                  "settings to resume, or use another --out"
                                  % (out, key, json.dumps(recorded[key]), json.dumps(value)))


def write_settings(out, settings, extra=None):
    """Write OUT/experiment.json: the trial settings (checked on resume) and ``extra``."""
    record = OrderedDict([("trial_settings", settings)])
    record.update(extra or {})
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, SETTINGS_FILE)
    with open(path + ".tmp", "w", encoding="utf-8") as stream:
        json.dump(record, stream, indent=2)
        stream.write("\n")
    os.replace(path + ".tmp", path)


# run_trial's exit statuses (its docstring): 0 completed or timed out, 1 the trial could not
# run, 2 bad arguments, 3 the disk is full, 130 interrupted.
EXIT_OK, EXIT_FAILED, EXIT_BAD_ARGS, EXIT_DISK_FULL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

# A run's status: a trial's outcome (TrialStatus'), or what kept it from having one.
FAILED, NOT_RUN = "failed", "not_run"


def classify(returncode, metrics, stop_requested=False, error=""):
    """A run_trial's outcome: (status, retry, reason).

    status: completed, timed_out, interrupted (stopped by the experiment: stop_requested)
    or failed;
    retry: whether another attempt could succeed (bad arguments, a full disk cannot);
    reason: why it failed, in words ("" otherwise). error: the runner's own error line, if
    any.
    """
    if returncode == EXIT_OK and is_finished(metrics):
        return (TIMED_OUT if metrics.get("timed_out") else COMPLETED), False, ""
    if returncode == EXIT_OK and metrics and metrics.get("starved") is True:
        return FAILED, True, starved_reason(metrics)
    if stop_requested:
        # Whatever its exit status (a SIGTERM before run_trial set up its handler is -15),
        # a trial the experiment stopped is interrupted, to be rerun on resuming.
        return INTERRUPTED, False, ""
    if returncode == EXIT_BAD_ARGS:
        return FAILED, False, "run_trial refused its arguments: %s" % (error or "exit 2")
    if returncode == EXIT_DISK_FULL:
        return FAILED, False, error or "run_trial found the disk full (exit 3)"
    if returncode == EXIT_OK:
        reason = "run_trial exited 0 but metrics.json %s" % (
            "is missing" if metrics is None else
            "is not complete (outcome %s)" % metrics.get("outcome"))
    elif returncode == EXIT_INTERRUPTED:
        reason = "run_trial was interrupted by a signal the experiment did not send"
    elif returncode is not None and returncode < 0:
        reason = "run_trial was killed by signal %d" % -returncode
    else:
        reason = "run_trial exited %s" % returncode
    if error:
        reason += ": " + error
    return FAILED, True, reason
