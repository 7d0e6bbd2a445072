"""run_experiment: the whole simulated experiment, its trials spread over a Dask cluster.

Plans the within-subjects design (caa_mi_sim.experiment: per participant a
secondary-task-only baseline, then MI and CAA-MI in counterbalanced order, one seed per
participant), skips the trials a previous run finished, runs the rest as run_trial
processes on Dask workers (caa_mi_sim.cluster and caa_mi_sim.trial_task: --jobs local
worker processes, or the workers of --scheduler), retries a failed trial --retries times,
and writes trials.csv, summary.md, summary.json and box plots (with --vary also sweep.md
and sweep.png) into --out, with a copy of the population the trials were drawn from
(population.yaml: its provenance says which of the paper's columns it was fitted to).
When a trial finds its disk full, no further trial is started (the finished ones are
kept; run again to resume).

Exit status: 0 every trial finished, 1 some trials failed (listed at the end), the disk is
full, or the cluster could not be used, 2 bad arguments (an unwritable --out too),
130 interrupted.
"""
import argparse
import hashlib
import os
import re
import shutil
import signal
import sys
import time
from collections import OrderedDict

from caa_mi.folders import writable_folder
from caa_mi_experiment.director import DirectorParameters
from caa_mi_experiment.recorder import MIN_FREE_MB, DiskFull, check_free_space
from caa_mi_experiment.trial import fitted_conditions
from caa_mi_sim.cluster import STAGING, Experiment, clock, close_quietly, connect
from caa_mi_sim.experiment import (COMPLETED, FAILED, INTERRUPTED, NOT_RUN, TIMED_OUT, VARIABLES,
                                   ExperimentError, check_settings, check_sweep_schedules, design,
                                   format_value, parse_vary, read_metrics, split_finished,
                                   write_settings)
from caa_mi_sim.operator_profile import (SHIPPED_POPULATIONS, PopulationError,
                                         population_path, population_provenance)
from caa_mi_sim.run_trial import ENGINES, REAL_TIME_FACTORS_HELP
from caa_mi_sim.trial_task import run_trial_task

#: Wall-clock limit of one trial: a guard against a hung simulation (sim time that stops),
#: generous enough for a heavily loaded machine (real-time factor 0.05).
WALL_LIMIT_BASE_S = 900.0
WALL_LIMIT_PER_SIM_S = 20.0
#: The population the trials were drawn from, copied into OUT (analyze --population).
POPULATION_FILE = "population.yaml"


# --------------------------------------------------------------------------- the outputs

def trial_rows(plan, relative_to):
    """analysis.rows.trial_row for every planned trial that has metrics (bags relative)."""
    from caa_mi_experiment.analysis.rows import trial_row
    rows = []
    for trial in plan:
        metrics = read_metrics(trial.out)
        if metrics is None:
            continue
        bag = os.path.relpath(os.path.join(trial.out, "trial.bag"), relative_to)
        rows.append(trial_row(metrics, order=trial.order, bag=bag))
    return rows


def _failure_lines(failures):
    return ["- %s: %s" % (f["trial"], f["reason"]) for f in failures]


def write_outputs(directory, plan, failures, extra=None, fitted_to=None, retried=()):
    """trials.csv, summary.md, summary.json and box plots of ``plan`` into ``directory``.

    failures: [{"trial", "reason"}] listed in summary.md and summary.json, since a trial
    that never produced metrics has no row; retried: [{"trial", "attempts", "reasons"}],
    the finished trials that needed more than one attempt (a starved one among them), in
    summary.json; fitted_to: the conditions the population was fitted to (summarize's).
    Returns (rows, summary, markdown).
    """
    from caa_mi_experiment.analysis.report import summary_markdown, write_report
    from caa_mi_experiment.analysis.stats import summarize
    rows = trial_rows(plan, directory)
    summary = summarize(rows, fitted_to=fitted_to)
    markdown = summary_markdown(summary)
    if failures:
        markdown += "\n## Failed trials (no result)\n\n" + "\n".join(
            _failure_lines(failures)) + "\n"
    record = OrderedDict(summary)
    record["failed"] = failures
    record["retried"] = list(retried)
    record.update(extra or {})
    write_report(directory, rows, markdown, record)
    return rows, summary, markdown


def write_sweep_outputs(out, sweep, plan, failures, fitted_to=None, retried=()):
    """Per value: the outputs of :func:`write_outputs` in its directory; in ``out``:
    sweep.md, sweep.png, and trials.csv, summary.md, summary.json over all values."""
    from caa_mi_experiment.analysis import sweeps
    from caa_mi_experiment.analysis.report import write_report
    results, sections, summaries = OrderedDict(), [], OrderedDict()
    for value in sweep.values:
        group = sweep.directory(value)
        trials = [t for t in plan if t.group == group]
        group_failures = [f for f in failures if f["trial"].startswith(group + "/")]
        rows, summary, markdown = write_outputs(
            os.path.join(out, group), trials, group_failures,
            {"vary": {sweep.name: value}}, fitted_to,
            [r for r in retried if r["trial"].startswith(group + "/")])
        # 30 rather than 30.0 in the sweep's tables, as in the directory names.
        results[value if isinstance(value, str) or not float(value).is_integer()
                else int(value)] = rows
        summaries[format_value(value)] = summary
        # Each value's summary under a heading of its own: its headings go two levels down.
        sections.append("## %s = %s (%s/)\n\n%s" % (
            sweep.name, format_value(value), group,
            re.sub(r"^(#+) ", r"\1## ", markdown, flags=re.MULTILINE)))
    sweep_summary = sweeps.sweep_summary(results)
    table = sweeps.sweep_markdown(sweep_summary, varied=sweep.name)
    with open(os.path.join(out, "sweep.md"), "w", encoding="utf-8") as stream:
        stream.write("# CAA-MI minus MI against %s\n\n%s" % (sweep.name, table))
    sweeps.sweep_plot(sweep_summary, os.path.join(out, "sweep.png"), varied=sweep.name)
    record = OrderedDict([("vary", sweep.name), ("sweep", sweep_summary),
                          ("by_value", summaries), ("failed", failures),
                          ("retried", list(retried))])
    # No box plots over all values: each value's directory has its own.
    write_report(out, trial_rows(plan, out),
                 "# Sweep of %s\n\n%s\n%s" % (sweep.name, table, "\n".join(sections)), record,
                 plots=False)
    return table


# --------------------------------------------------------------------------- the command

def parse_args(argv):
    """The command line; see --help."""
    parser = argparse.ArgumentParser(
        prog="run_experiment", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="""\
design: participants 1..N; each runs a secondary-task-only baseline (unless --no-baseline),
  then one trial per controller: odd participants MI first, even CAA-MI first. All
  sessions of participant i share the seed SEED*1000 + i (the same schedule for both
  controllers: a paired comparison). Directories: OUT/trials/p01_baseline, p01_mi,
  p01_caa_mi, ...; with --vary NAME=V1,V2 the whole design once per value, in
  OUT/vary_NAME_V1/...
resuming: run the same command again: trials whose metrics.json says complete (or timed
  out) are skipped; interrupted or failed ones run again.
clusters: --jobs N starts N local worker processes. --scheduler tcp://HOST:8786 uses a
  running cluster: its workers need the workspace built and sourced (source
  devel/setup.bash; PATH with .venv/bin) before `dask worker tcp://HOST:8786
  --nthreads 1` starts; by default they send each trial's files back to this client
  (--files return: no shared storage needed; a bag is tens to hundreds of MB). With OUT
  on a filesystem every worker mounts at the same path, --files shared writes there
  directly.
Ctrl-C: trials not started are cancelled, running ones stop cleanly (bag closed, metrics
  marked incomplete) and are rerun on the next run; exit status 130.

example: rosrun caa_mi_sim run_experiment --participants 8 --jobs 2 --out experiments/e1""")
    parser.add_argument("--participants", type=int, default=8, metavar="N",
                        help="participants N (default 8)")
    parser.add_argument("--jobs", type=int, default=2, metavar="N",
                        help="local worker processes, i.e. trials at once (default 2)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="use the Dask cluster at ADDR (tcp://HOST:8786) instead of --jobs")
    parser.add_argument("--files", choices=("shared", "return"),
                        help="shared: workers write under --out; return: workers send the "
                             "files back (default: shared with --jobs, return with "
                             "--scheduler)")
    parser.add_argument("--out", default="experiments/latest", metavar="DIR",
                        help="output directory (default experiments/latest)")
    parser.add_argument("--seed", type=int, default=1, metavar="SEED",
                        help="base seed: participant i gets SEED*1000 + i (default 1)")
    parser.add_argument("--replicates", type=int, default=1, metavar="K",
                        help="run each participant's sessions K times, each replicate with "
                             "seeds of its own (default 1); the analysis pairs each "
                             "participant's means and reports the SD between replicates")
    parser.add_argument("--engine", choices=ENGINES, default=ENGINES[0],
                        help="run_trial's engine for every session: ros, each on a master of "
                             "its own (default), or lockstep, each in one process, unpaced "
                             "and deterministic (see run_trial --help)")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="X",
                        help="sim s per wall s, passed to every run_trial (default: "
                             "run_trial's: %s)" % REAL_TIME_FACTORS_HELP)
    parser.add_argument("--timeout", type=float, default=DirectorParameters.timeout,
                        metavar="SIM_S", help="sim s before a trial ends as timed out "
                        "(default %g)" % DirectorParameters.timeout)
    parser.add_argument("--waypoints", type=int, default=0, metavar="N",
                        help="visit only the first N waypoints (default 0: all)")
    parser.add_argument("--vary", metavar="NAME=V1,V2,...",
                        help="run the design once per value of NAME, one of: %s"
                             % ", ".join(VARIABLES))
    parser.add_argument("--population", metavar="FILE|NAME",
                        help="the simulated operators' population: a file (a --scheduler's "
                             "workers need it at the same path) or a shipped population's "
                             "name (%s); default: the package's config/operator_population"
                             ".yaml, fitted to the paper's MI column and baseline"
                             % ", ".join(SHIPPED_POPULATIONS))
    parser.add_argument("--no-baseline", action="store_true",
                        help="no secondary-task-only baseline sessions")
    parser.add_argument("--retries", type=int, default=1, metavar="N",
                        help="further attempts of a failed trial (default 1)")
    args = parser.parse_args(argv)
    checks = [(args.jobs >= 1, "--jobs must be >= 1"),
              (args.retries >= 0, "--retries must be >= 0"),
              (args.timeout > 0, "--timeout must be > 0"),
              (args.waypoints >= 0, "--waypoints must be >= 0"),
              (args.real_time_factor is None or args.real_time_factor >= 0,
               "--real-time-factor must be >= 0")]
    for ok, message in checks:
        if not ok:
            parser.error(message)
    if args.engine == "lockstep" and args.real_time_factor is not None:
        parser.error("--engine lockstep runs unpaced: no --real-time-factor")
    try:
        args.sweep = parse_vary(args.vary) if args.vary else None
        check_sweep_schedules(args.sweep, args.waypoints)
    except ExperimentError as error:
        parser.error(str(error))
    if args.files is None:
        args.files = "return" if args.scheduler else "shared"
    return args


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def main(argv=None, task=run_trial_task):
    """Run the experiment; see --help. task: the task function (tests inject a fake)."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    wall_start = time.monotonic()
    out = os.path.abspath(args.out)
    options = [("--timeout", format_value(args.timeout)), ("--waypoints", str(args.waypoints))]
    if args.real_time_factor is not None:
        options.append(("--real-time-factor", format_value(args.real_time_factor)))
    if args.engine != ENGINES[0]:
        options.append(("--engine", args.engine))
    population = os.path.abspath(population_path(args.population))
    if args.population:
        # A shipped population by its name: each worker finds it in its own workspace.
        options.append(("--population", args.population if args.population
                        in SHIPPED_POPULATIONS else population))
    try:
        provenance = population_provenance(population)
        with open(population, "rb") as stream:
            population_text = stream.read()
    except (PopulationError, OSError) as error:
        print("run_experiment: error: --population: %s" % error, file=sys.stderr)
        return 2
    fitted_to = fitted_conditions(provenance)
    # The engine changes a result (lockstep's delays are modelled, the ROS engine's real):
    # an experiment is resumed on the engine it started on; and on the population.
    settings = OrderedDict([("seed", args.seed), ("timeout", args.timeout),
                            ("waypoints", args.waypoints), ("engine", args.engine),
                            ("population_sha256", hashlib.sha256(population_text).hexdigest())])
    try:
        writable_folder(out, "--out")
        plan = design(args.participants, args.seed, out, not args.no_baseline, options,
                      args.sweep, args.replicates)
        check_settings(out, settings)
        todo, done = split_finished(plan)
    except (ExperimentError, ValueError) as error:
        print("run_experiment: error: %s" % error, file=sys.stderr)
        return 2
    if todo:
        try:
            check_free_space(out, MIN_FREE_MB, "run_trial --min-free")
        except DiskFull as error:
            print("run_experiment: error: %s" % error, file=sys.stderr)
            return 1
    with open(os.path.join(out, POPULATION_FILE), "wb") as stream:
        stream.write(population_text)
    write_settings(out, settings, OrderedDict([
        ("population", population),
        ("participants", args.participants), ("baseline", not args.no_baseline),
        ("vary", args.vary), ("real_time_factor", args.real_time_factor),
        ("command", ["run_experiment"] + list(sys.argv[1:] if argv is None else argv))]))
    where = args.scheduler or "%d local workers" % args.jobs
    print("run_experiment: %d participants, %d sessions%s; %d finished already (skipped), "
          "%d to run on %s; output in %s" % (
              args.participants, len(plan),
              " (%s = %s)" % (args.sweep.name, ", ".join(format_value(v) for v in
                                                         args.sweep.values))
              if args.sweep else "", len(done), len(todo), where, out), flush=True)

    outcomes, interrupted, disk_full = {}, False, None
    previous = signal.signal(signal.SIGTERM, _interrupt)  # kill PID stops it like Ctrl-C
    client = cluster = None
    try:
        if todo:
            try:
                client, cluster = connect(args.scheduler, args.jobs)
            except Exception as error:  # any failure to connect or start: one line, exit 1
                print("run_experiment: error: cannot use the cluster (%s): %s: %s"
                      % (where, type(error).__name__, error), file=sys.stderr)
                return 1
            if args.scheduler and not client.nthreads():
                print("run_experiment: the scheduler has no workers yet; the trials wait "
                      "for them", file=sys.stderr)
            experiment = Experiment(
                client, out, task=task, retries=args.retries, return_files=args.files == "return",
                wall_limit_s=WALL_LIMIT_BASE_S + WALL_LIMIT_PER_SIM_S * args.timeout)
            outcomes = experiment.run(todo)
            interrupted, disk_full = experiment.interrupted, experiment.disk_full
    except KeyboardInterrupt:  # while the cluster was starting
        interrupted = True
    finally:
        close_quietly(client, cluster)
        signal.signal(signal.SIGTERM, previous)
        shutil.rmtree(os.path.join(out, STAGING), ignore_errors=True)

    # Never silently dropped: without an interrupt, a trial that did not finish (it failed,
    # or a task reported it not run or interrupted) is a failure.
    failures = [{"trial": key, "attempts": len(o.attempts),
                 "reason": (o.final["reason"] or o.status) if o.final else "no result"}
                for key, o in outcomes.items() if o.status not in (COMPLETED, TIMED_OUT)]
    retried = [{"trial": key, "attempts": len(o.attempts),
                "reasons": [a["reason"] for a in o.attempts[:-1]]}
               for key, o in outcomes.items()
               if o.status in (COMPLETED, TIMED_OUT) and len(o.attempts) > 1]
    wall = time.monotonic() - wall_start
    if interrupted:
        stopped = sum(o.status in (INTERRUPTED, NOT_RUN) for o in outcomes.values())
        for line in _failure_lines([f for f in failures
                                    if outcomes[f["trial"]].status == FAILED]):
            print("run_experiment: failed before the interrupt: " + line[2:], file=sys.stderr)
        print("run_experiment: interrupted after %s: %d trials not finished; run the same "
              "command again to resume" % (clock(wall), stopped), file=sys.stderr)
        return 130
    if disk_full:  # no summary either: nothing more is written to a full disk
        for line in _failure_lines([f for f in failures
                                    if outcomes[f["trial"]].status == FAILED]):
            print("run_experiment: failed: " + line[2:], file=sys.stderr)
        print("run_experiment: error: the disk is full, so %d trials were not started (%s); "
              "the finished trials are kept: free space, then run the same command again to "
              "resume" % (sum(o.status == NOT_RUN for o in outcomes.values()), disk_full),
              file=sys.stderr)
        return 1
    if args.sweep:
        table = write_sweep_outputs(out, args.sweep, plan, failures, fitted_to, retried)
        print(table)
        print("files: %s/{summary.md, summary.json, trials.csv, sweep.md, sweep.png, "
              "vary_*/}" % out)
    else:
        _, _, markdown = write_outputs(out, plan, failures, fitted_to=fitted_to,
                                       retried=retried)
        print(markdown.split("## Tests")[0].rstrip() + "\n")
        print("files: %s/{trials.csv, summary.md, summary.json, box_*.png, population.yaml, "
              "trials/}" % out)
    ran = len(outcomes)
    print("wall time %s for %d trials run (%d skipped as finished; %d needed more than one "
          "attempt: summary.json's retried)" % (clock(wall), ran, len(done), len(retried)))
    if failures:
        print("run_experiment: %d trials failed:" % len(failures), file=sys.stderr)
        for line in _failure_lines(failures):
            print("  " + line, file=sys.stderr)
        return 1
    return 0
