"""``run_trial --engine lockstep``: one trial (or with --baseline the secondary-task-only
session) in this process (caa_mi_sim.lockstep), with the
ROS engine's outputs made by the same code: participant.yaml (run_trial.prepare_out),
trial.bag with the recorder's topics, metrics.json and timeline.png
(run_trial.write_results), and lockstep.log, the nodes' log lines with their sim time.

Exit status as run_trial's: 0 completed or timed out, 1 the trial could not run,
2 a node refused its configuration, 3 the disk is full, 130 interrupted (Ctrl-C, SIGTERM).
"""
import os
import signal
import sys
import time

from caa_mi_experiment.recorder import DISK_FULL_EXIT, DiskFull, recorded_topics
from caa_mi_experiment.trial import INTERRUPTED
from caa_mi_sim.lockstep.bus import Bag
from caa_mi_sim.lockstep.engine import LockstepTrial
from caa_mi_sim.lockstep.launch import BASELINE_NODES, TRIAL_NODES, TrialLaunch
from caa_mi_sim.operator_profile import PopulationError, describe_profile
from caa_mi_sim.run_trial import (BASELINE, Progress, launch_arguments, launch_file, prepare_out,
                                  print_summary, progress_line, write_results)

#: wall s between two progress lines when the output is not a terminal
PROGRESS_PERIOD = 15.0
LOG = "lockstep.log"


def _error(message):
    print("run_trial: error: %s" % message, file=sys.stderr)


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


class _Printer:
    """The progress line from each trial/status, as the ROS runner shows it."""

    def __init__(self, progress, quiet, started):
        self.progress, self.started = progress, started
        self.tty = sys.stdout.isatty() and not quiet
        self.quiet = quiet
        self._last = -PROGRESS_PERIOD

    def __call__(self, status):
        self.progress.on_status(status)
        wall = time.monotonic() - self.started
        if self.quiet or not (self.tty or wall - self._last >= PROGRESS_PERIOD):
            return
        self._last = wall
        line = progress_line(status, wall)
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", flush=True)


def _build(args, out, log):
    """The session and its bag, from trial.launch (sim_baseline.launch with --baseline) with
    run_trial's arguments."""
    launch = TrialLaunch(launch_file("sim_baseline.launch" if args.baseline else "trial.launch"),
                         launch_arguments(args, out),
                         BASELINE_NODES if args.baseline else TRIAL_NODES)
    topics, compression = recorded_topics(
        camera=launch.option("trial_recorder", "--camera") == "true")
    bag = Bag(os.path.join(out, "trial.bag"), topics, compression)
    try:
        return LockstepTrial(launch, bag, log, args.baseline), bag
    except BaseException:
        bag.close()
        raise


def run_lockstep(args):
    """Run the trial of run_trial's ``args`` in this process; return the exit status."""
    out = os.path.abspath(args.out)
    try:
        profile = prepare_out(args, out)
    except DiskFull as error:
        _error(error)
        return DISK_FULL_EXIT
    except (PopulationError, ValueError, OSError) as error:
        _error(error)
        return 2
    if not args.quiet:
        print("run_trial: %s, controller %s, seed %d, lockstep engine" % (
            describe_profile(profile), BASELINE if args.baseline else args.controller,
            args.seed), flush=True)
    started = time.monotonic()
    progress = Progress()
    printer = _Printer(progress, args.quiet, started)
    previous = signal.signal(signal.SIGTERM, _interrupt)  # kill PID ends it as Ctrl-C does
    outcome, trial, bag = "ended", None, None
    with open(os.path.join(out, LOG), "w", encoding="utf-8") as log_file:
        def log(level, now, text):
            log_file.write("[%s] [%.3f]: %s\n" % (level, now, text))
        try:
            trial, bag = _build(args, out, log)
            trial.director.on_status = printer
            trial.run()
        except KeyboardInterrupt:
            outcome = INTERRUPTED
            if trial is not None:
                trial.interrupt()
        except DiskFull as error:
            _error(error)
            return DISK_FULL_EXIT
        except (ValueError, RuntimeError, FileNotFoundError) as error:
            log("FATAL", trial.bus.now if trial else 0.0, str(error))
            _error("%s; see %s" % (error, os.path.join(out, LOG)))
            # Before the trial is built, a node refusing its parameters is a bad argument
            # (its ROS node would end with a FATAL line); once it runs, the trial failed.
            return 2 if trial is None and isinstance(error, ValueError) else 1
        finally:
            signal.signal(signal.SIGTERM, previous)
            if bag is not None:
                bag.close()
            if trial is not None:
                trial.close()
    if printer.tty:
        print()
    if trial is None:
        _error("interrupted before the trial started")
        return 130
    metrics = write_results(out, outcome, time.monotonic() - started, 0,
                            progress.real_time_factor(), "lockstep")
    if not args.quiet:
        print_summary(metrics, out, LOG)
    return 130 if outcome == INTERRUPTED else 0
