"""calibrate_population: fit the simulated operators' population to the paper's MI column
and baseline, and write it as a population file with its provenance.

Each candidate population (caa_mi_sim.calibration: the centres of a few parameter ranges)
is judged on --participants simulated participants, each with an MI trial and a
secondary-task-only baseline (never a CAA-MI trial: that column is the out-of-sample
test), the same participants and seeds for every candidate. The sessions run as run_trial
processes on the Dask engine (--jobs local workers, or --scheduler's), by default on the
deterministic lockstep engine. The search (differential evolution, --search-seed) runs a
generation of candidates at once; every evaluation is logged in WORK/evaluations.jsonl and
its sessions kept under WORK/evaluations/, so the same command again goes on where it
stopped (Ctrl-C leaves everything finished usable).

Exit status: 0 the population was written, 1 the cluster could not be used or every
candidate failed, 2 bad arguments, 130 interrupted.
"""
import argparse
import dataclasses
import datetime
import hashlib
import os
import signal
import sys
import time
from collections import OrderedDict

from caa_mi.folders import writable_folder
from caa_mi.yaml_file import read_yaml_file
from caa_mi_experiment.analysis.stats import PAPER_PARTICIPANTS
from caa_mi_experiment.trial import BASELINE, CAA_MI, MI
from caa_mi_sim import calibration as cal
from caa_mi_sim.cluster import Experiment, clock, close_quietly, connect
from caa_mi_sim.experiment import ExperimentError, design, is_finished, read_metrics, split_finished
from caa_mi_sim.operator_profile import PopulationError, parse_population, population_path
from caa_mi_sim.provenance import workspace_commit
from caa_mi_sim.run_trial import ENGINES
from caa_mi_sim.trial_task import run_trial_task

PROG = "calibrate_population"
#: The population a fit starts from by default: the hand-drawn ranges.
BASE_POPULATION = "uncalibrated"
#: Wall-clock limit of one session, as run_experiment's (a guard against a hung one).
WALL_LIMIT_S = 900.0 + 20.0 * 600.0


class Interrupted(Exception):
    """Ctrl-C during a generation: the finished evaluations are logged."""


def parse_args(argv):
    """The command line; exits 2 with a message on a bad value."""
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__.split("\n\n")[0].replace("\n", " "),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="fitted: the centres of %s; each range keeps the base population's width.\n"
               "targets (the paper's, %d participants): %s.\n"
               "objective: %s.\n"
               "Then run the experiment on it, on either engine, to see the fitted rows and "
               "the predicted CAA-MI ones beside the paper's intervals:\n"
               "  rosrun caa_mi_sim run_experiment --population FILE.yaml"
               % (", ".join(cal.FREE), PAPER_PARTICIPANTS,
                  "; ".join(cal.target_name(t) for t in cal.TARGETS), cal.OBJECTIVE_TEXT))
    parser.add_argument("--out", required=True, metavar="FILE.yaml",
                        help="the fitted population file to write")
    parser.add_argument("--work", metavar="DIR",
                        help="the fit's sessions and evaluation log (default: FILE's name "
                             "without .yaml, plus .work); the same DIR resumes")
    parser.add_argument("--base", metavar="FILE|NAME",
                        help="the population whose ranges are moved: a file or a shipped "
                             "population's name (default %s: the hand-drawn ranges the "
                             "package's fitted population was fitted from)" % BASE_POPULATION)
    parser.add_argument("--participants", type=int, default=PAPER_PARTICIPANTS, metavar="N",
                        help="simulated participants per evaluation (default %d, as the "
                             "paper)" % PAPER_PARTICIPANTS)
    parser.add_argument("--generations", type=int, default=10, metavar="G",
                        help="generations of the search after the first (default 10)")
    parser.add_argument("--popsize", type=int, default=2, metavar="S",
                        help="candidates per generation, per fitted parameter (default 2: "
                             "%d a generation)" % (2 * len(cal.FREE)))
    parser.add_argument("--search-seed", type=int, default=0, metavar="SEED",
                        help="the search's seed (default 0)")
    parser.add_argument("--seed", type=int, default=1, metavar="SEED",
                        help="the sessions' base seed: participant i gets SEED*1000 + i, in "
                             "every evaluation (default 1)")
    parser.add_argument("--engine", choices=ENGINES, default="lockstep",
                        help="run_trial's engine (default lockstep: deterministic, so a "
                             "candidate's value repeats exactly)")
    parser.add_argument("--waypoints", type=int, default=0, metavar="N",
                        help="visit only the first N waypoints (default 0: all; fewer is a "
                             "quick check, not a fit to the paper's full trials)")
    parser.add_argument("--jobs", type=int, default=2, metavar="N",
                        help="local worker processes, i.e. sessions at once (default 2)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="use the Dask cluster at ADDR (tcp://HOST:8786) instead of --jobs; "
                             "its workers write under --work, which they must share")
    parser.add_argument("--retries", type=int, default=1, metavar="N",
                        help="further attempts of a failed session (default 1)")
    args = parser.parse_args(argv)
    for ok, message in ((args.participants >= 1, "--participants must be >= 1"),
                        (args.generations >= 0, "--generations must be >= 0"),
                        (args.popsize >= 1, "--popsize must be >= 1"),
                        (args.search_seed >= 0, "--search-seed must be >= 0"),
                        (args.waypoints >= 0, "--waypoints must be >= 0"),
                        (args.jobs >= 1, "--jobs must be >= 1"),
                        (args.retries >= 0, "--retries must be >= 0")):
        if not ok:
            parser.error(message)
    if not args.out.endswith((".yaml", ".yml")):
        parser.error("--out must name a .yaml file")
    if args.work is None:
        args.work = os.path.splitext(args.out)[0] + ".work"
    return args


def _sha256(path):
    with open(path, "rb") as stream:
        return hashlib.sha256(stream.read()).hexdigest()


class Fit:
    """One fit: the base population, the sessions every candidate runs, the log, and the
    Dask experiment that runs a generation's sessions."""

    def __init__(self, args, base_data, experiment, log=print):
        self.args, self.base_data, self.experiment, self.say = args, base_data, experiment, log
        self.log = cal.EvaluationLog(os.path.join(args.work, "evaluations.jsonl"))
        self.evaluated = 0  # simulated in this run (not read back from the log)

    def plan(self, values):
        """A candidate's sessions: per participant its baseline and its MI trial (no CAA-MI:
        that column is the out-of-sample test), under WORK/evaluations/<name>/."""
        name = cal.candidate_name(values)
        root = os.path.join(self.args.work, "evaluations", name)
        population = os.path.join(root, "population.yaml")
        os.makedirs(root, exist_ok=True)
        with open(population, "w", encoding="utf-8") as stream:
            stream.write(cal.fitted_population(self.base_data, values, {"candidate": name}))
        options = [("--engine", self.args.engine), ("--population", population),
                   ("--waypoints", str(self.args.waypoints))]
        sessions = [dataclasses.replace(t, group=name) for t in
                    design(self.args.participants, self.args.seed, root, True, options)
                    if t.controller != CAA_MI]
        assert all(t.controller in (MI, BASELINE) for t in sessions)
        return sessions

    def evaluate(self, candidates):
        """The objectives of a generation's candidates: those logged read back, the others'
        sessions run together on the cluster, then scored and logged."""
        todo = OrderedDict()
        for values in candidates:
            if self.log.get(values) is None and cal.candidate_key(values) not in todo:
                todo[cal.candidate_key(values)] = (values, self.plan(values))
        sessions = split_finished([s for _, plan in todo.values() for s in plan])[0]
        if sessions:
            self.experiment.run(sessions)
            if self.experiment.interrupted:
                raise Interrupted()
        for values, plan in todo.values():
            self.log.add(self.score(values, plan))
            self.evaluated += 1
        return [self.log.get(values)["objective"] for values in candidates]

    def score(self, values, plan):
        """A candidate's log entry: its centres, objective, z per target and statistics."""
        from caa_mi_experiment.analysis.rows import trial_row
        from caa_mi_experiment.analysis.stats import summarize
        rows, failed = [], []
        for session in plan:
            metrics = read_metrics(session.out)
            if is_finished(metrics):
                rows.append(trial_row(metrics, order=session.order))
            else:
                failed.append(session.name)
        summary = summarize(rows)
        value, terms = cal.objective(summary)
        return OrderedDict([
            ("name", cal.candidate_name(values)),
            ("centres", OrderedDict(zip(cal.FREE, cal.candidate_key(values)))),
            ("objective", value), ("terms", terms),
            ("achieved", OrderedDict((cal.target_name(t), cal.simulated_value(summary, t))
                                      for t in cal.TARGETS)),
            ("failed_sessions", failed)])

    def provenance(self, best, result):
        """What the fitted file records of its making."""
        paper = OrderedDict((cal.target_name(t), OrderedDict(zip(
            ("value", "standard_error"), [round(v, 4) for v in cal.paper_value(t)])))
            for t in cal.TARGETS)
        return OrderedDict([
            ("fitted_to", [MI, BASELINE]),
            ("fitted_parameters", OrderedDict((name, [low, high]) for name, (low, high, _, _)
                                              in cal.FREE.items())),
            ("objective", cal.OBJECTIVE_TEXT),
            ("objective_value", round(best["objective"], 4)),
            ("z_per_target", OrderedDict((k, None if v is None else round(v, 3))
                                         for k, v in best["terms"].items())),
            ("data", OrderedDict([
                ("source", "the paper's table (MI column and baseline, %d participants); its "
                           "CAA-MI column is not used" % PAPER_PARTICIPANTS),
                ("targets", paper)])),
            ("achieved", OrderedDict((k, None if v is None else round(v, 4))
                                      for k, v in best["achieved"].items())),
            ("participants_per_evaluation", self.args.participants),
            ("seeds", OrderedDict([("sessions_base_seed", self.args.seed),
                                   ("search_seed", self.args.search_seed),
                                   ("population_seed", 0)])),
            ("engine", self.args.engine),
            ("waypoints", self.args.waypoints or "all"),
            ("search", "scipy.optimize.differential_evolution, popsize %d, %d generations "
                       "after the first, %d evaluations logged (%s)" % (
                           self.args.popsize, self.args.generations, len(self.log.entries),
                           result.message)),
            ("base_population", self.args.base_name),
            ("base_population_sha256", _sha256(self.args.base)),
            ("commit", workspace_commit()),
            ("written", datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds")),
        ])


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def main(argv=None, task=run_trial_task):
    """Run the fit; see --help. task: the session task (tests inject a fake)."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    args.base_name = args.base or BASE_POPULATION
    args.base = population_path(args.base_name)
    wall_start = time.monotonic()
    try:
        base_data = read_yaml_file(args.base, PopulationError)
        parse_population(base_data, args.base)
        writable_folder(os.path.abspath(args.work), "--work")
        writable_folder(os.path.dirname(os.path.abspath(args.out)), "--out's folder")
        log = cal.EvaluationLog(os.path.join(args.work, "evaluations.jsonl"))
    except (PopulationError, ExperimentError, ValueError) as error:
        print("%s: error: %s" % (PROG, error), file=sys.stderr)
        return 2
    print("%s: %d participants an evaluation (an MI trial and a baseline each), %d candidates "
          "a generation, %d generations after the first, on the %s engine; %d evaluations "
          "logged already in %s" % (PROG, args.participants, args.popsize * len(cal.FREE),
                                    args.generations, args.engine, len(log.entries),
                                    args.work), flush=True)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    client = cluster = None
    try:
        try:
            client, cluster = connect(args.scheduler, args.jobs)
        except Exception as error:  # any failure to connect or start: one line, exit 1
            print("%s: error: cannot use the cluster (%s): %s: %s"
                  % (PROG, args.scheduler or "%d local workers" % args.jobs,
                     type(error).__name__, error), file=sys.stderr)
            return 1
        experiment = Experiment(client, os.path.abspath(args.work), task=task,
                                retries=args.retries, wall_limit_s=WALL_LIMIT_S, name=PROG)
        fit = Fit(args, base_data, experiment)
        generation = [0]

        def on_generation(best, convergence):
            generation[0] += 1
            entry = fit.log.get(best)
            print("%s: generation %d: best objective %.2f at %s (%s elapsed)" % (
                PROG, generation[0], entry["objective"] if entry else float("nan"),
                ", ".join("%s %.3f" % kv for kv in zip(cal.FREE, best)),
                clock(time.monotonic() - wall_start)), flush=True)

        x0 = list(cal.centres(parse_population(base_data)).values())
        result = cal.search(fit.evaluate, x0, args.search_seed, args.generations,
                            args.popsize, on_generation)
    except (Interrupted, KeyboardInterrupt):
        print("%s: interrupted after %s: the finished evaluations are logged in %s; run the "
              "same command again to go on" % (PROG, clock(time.monotonic() - wall_start),
                                                args.work), file=sys.stderr)
        return 130
    finally:
        close_quietly(client, cluster)
        signal.signal(signal.SIGTERM, previous)
    best = fit.log.best()
    if best is None or best["objective"] >= cal.NO_VALUE_PENALTY:
        lacking = sorted({name for entry in fit.log.entries.values()
                          for name, z in entry["terms"].items() if z is None})
        print("%s: error: no candidate gave a value for every target (none for %s: a "
              "session failed, or too few --waypoints for the secondary task to start; see "
              "the sessions under %s)" % (PROG, ", ".join(lacking) or "?",
                                          os.path.join(args.work, "evaluations")),
              file=sys.stderr)
        return 1
    values = list(best["centres"].values())
    text = cal.fitted_population(base_data, values, fit.provenance(best, result))
    with open(args.out + ".tmp", "w", encoding="utf-8") as stream:
        stream.write(text)
    os.replace(args.out + ".tmp", args.out)
    print("%s: best objective %.2f (%d targets) after %d evaluations (%d simulated in this "
          "run, %s):" % (PROG, best["objective"], len(cal.TARGETS), len(fit.log.entries),
                         fit.evaluated, clock(time.monotonic() - wall_start)))
    for target in cal.TARGETS:
        name = cal.target_name(target)
        paper, error = cal.paper_value(target)
        simulated = best["achieved"][name]
        print("  %-32s paper %7.2f (SE %5.2f)  simulated %s" % (
            name, paper, error, "—" if simulated is None else "%7.2f" % simulated))
    print("wrote %s; next: rosrun caa_mi_sim run_experiment --population %s"
          % (args.out, args.out))
    return 0
