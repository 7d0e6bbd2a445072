"""plan_study: how many participants a human study needs, by simulation.

For each protocol (the default one, or each value of each --vary), simulates a pool of
--pool participants, each under both controllers (run_experiment's design, no baselines,
on the Dask engine: --jobs local workers or --scheduler's; by default on the deterministic
lockstep engine), then estimates the power of a paired study of each size in
--participants by resampling that many participants from the pool, with replacement
(caa_mi_experiment.analysis.power: the analysis's own Wilcoxon and paired t-tests, its Holm
correction for a secondary endpoint, at --alpha). Each protocol's simulations go to
OUT/pool/ (or OUT/pool_NAME/vary_NAME_V/), run_experiment directories: the same command
again skips what finished, so an interrupted plan resumes, and a larger --pool only runs
the new participants.

Writes OUT/power.csv (a row per protocol, n and test), OUT/power.md (per protocol the
effect size with its CI and the smallest n reaching --target power, or "not within N"; the
power table; the population, its provenance, the engine and the commit), OUT/power.json
and OUT/power.png (the curves with their Monte-Carlo 95% bands). Warns when the population
was not fitted to the paper (calibrate_population).

Exit status: 0 done, 1 a simulation failed (the power of the protocols that have a pool is
written), 2 bad arguments, 130 interrupted (the finished trials are kept).
"""
import argparse
import json
import os
import signal
import sys
import time
from collections import OrderedDict

from caa_mi.folders import writable_folder
from caa_mi_experiment.analysis import power, stats
from caa_mi_experiment.analysis.rows import read_trials_csv
from caa_mi_experiment.trial import fitted_conditions
from caa_mi_sim import run_experiment
from caa_mi_sim.cluster import clock
from caa_mi_sim.experiment import (MAX_PARTICIPANTS, VARIABLES, ExperimentError,
                                   check_sweep_schedules, format_value, parse_vary,
                                   read_metrics)
from caa_mi_sim.operator_profile import (SHIPPED_POPULATIONS, PopulationError,
                                         population_path, population_provenance)
from caa_mi_sim.provenance import workspace_commit
from caa_mi_sim.run_trial import ENGINES
from caa_mi_sim.trial_task import run_trial_task

PROG = "plan_study"
SIZES = (8, 16, 24, 32, 48)
POOL = 30
FILES = ("power.csv", "power.md", "power.json", "power.png")


def _sizes(text):
    try:
        sizes = [int(item) for item in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError("%r: expected comma-separated whole numbers, e.g. "
                                         "8,16,24" % text) from None
    if any(n < 2 for n in sizes) or len(set(sizes)) != len(sizes):
        raise argparse.ArgumentTypeError("%r: each n must be >= 2 and given once" % text)
    return sorted(sizes)


def parse_args(argv):
    """The command line; see --help."""
    parser = argparse.ArgumentParser(
        prog=PROG, description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n\n".join(__doc__.split("\n\n")[1:]) + "\n\nexample: rosrun caa_mi_sim "
        "plan_study --endpoint ai_switches_to_teleop_unavailable --participants 8,16,24 "
        "--vary secondary_duration=60,120 --pool 30 --out studies/s1")
    parser.add_argument("--endpoint", default=stats.PRIMARY_METRIC, choices=list(stats.METRICS),
                        metavar="METRIC", help="the metric the study is powered on, one of "
                        "the analysis's table: %s (default %s, the primary endpoint)"
                        % (", ".join(stats.METRICS), stats.PRIMARY_METRIC))
    parser.add_argument("--participants", type=_sizes, default=list(SIZES), metavar="N,N,...",
                        help="study sizes to estimate the power of (default %s)"
                        % ",".join(str(n) for n in SIZES))
    parser.add_argument("--vary", action="append", default=[], metavar="NAME=V1,V2,...",
                        help="protocols: one per value of NAME, the others at their defaults "
                             "(repeatable, each NAME once); NAME one of %s; default: the "
                             "default protocol alone" % ", ".join(VARIABLES))
    parser.add_argument("--pool", type=int, default=POOL, metavar="P",
                        help="simulated participants per protocol, each under both "
                             "controllers (default %d)" % POOL)
    parser.add_argument("--out", default="studies/latest", metavar="DIR",
                        help="output directory (default studies/latest)")
    parser.add_argument("--resamples", type=int, default=power.RESAMPLES, metavar="R",
                        help="resamples per study size, at least %d (default %d)"
                        % (power.RESAMPLES, power.RESAMPLES))
    parser.add_argument("--alpha", type=float, default=power.ALPHA,
                        help="the tests' level (default %g)" % power.ALPHA)
    parser.add_argument("--target", type=float, default=power.TARGET_POWER,
                        help="the power a study size must reach (default %g)"
                        % power.TARGET_POWER)
    parser.add_argument("--power-seed", type=int, default=0, metavar="SEED",
                        help="seed of the resamples (default 0)")
    parser.add_argument("--engine", choices=ENGINES, default="lockstep",
                        help="run_trial's engine: lockstep (default: deterministic, unpaced) "
                             "or ros")
    parser.add_argument("--jobs", type=int, default=2, metavar="N",
                        help="local worker processes, i.e. trials at once (default 2)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="use the Dask cluster at ADDR (tcp://HOST:8786) instead of "
                             "--jobs (see run_experiment --help)")
    parser.add_argument("--population", metavar="FILE|NAME",
                        help="the simulated operators' population: a file or a shipped "
                             "population's name (%s); default: the package's fitted one"
                             % ", ".join(SHIPPED_POPULATIONS))
    parser.add_argument("--seed", type=int, default=1, metavar="SEED",
                        help="run_experiment's base seed (default 1)")
    parser.add_argument("--waypoints", type=int, default=0, metavar="N",
                        help="visit only the first N waypoints (default 0: all)")
    parser.add_argument("--timeout", type=float, default=None, metavar="SIM_S",
                        help="sim s before a trial ends as timed out (default: "
                             "run_experiment's)")
    parser.add_argument("--retries", type=int, default=1, metavar="N",
                        help="further attempts of a failed trial (default 1)")
    args = parser.parse_args(argv)
    checks = [(2 <= args.pool <= MAX_PARTICIPANTS,
               "--pool must be 2 to %d" % MAX_PARTICIPANTS),
              (args.resamples >= power.RESAMPLES,
               "--resamples must be >= %d" % power.RESAMPLES),
              (0 < args.alpha < 1, "--alpha must be in (0, 1)"),
              (0 < args.target < 1, "--target must be in (0, 1)"),
              (args.jobs >= 1, "--jobs must be >= 1"),
              (args.retries >= 0, "--retries must be >= 0"),
              (args.waypoints >= 0, "--waypoints must be >= 0"),
              (args.timeout is None or args.timeout > 0, "--timeout must be > 0")]
    for ok, message in checks:
        if not ok:
            parser.error(message)
    try:
        args.sweeps = [parse_vary(text) for text in args.vary]
        for sweep in args.sweeps or [None]:
            check_sweep_schedules(sweep, args.waypoints)
    except ExperimentError as error:
        parser.error(str(error))
    names = [s.name for s in args.sweeps]
    if len(set(names)) != len(names):
        parser.error("--vary: each NAME once (give all its values in one --vary)")
    return args


def protocols(args, out):
    """[(protocol name, its run_experiment directory, the run_experiment group directory,
    the sweep or None)] of the plan, in order."""
    if not args.sweeps:
        return [("default", os.path.join(out, "pool"), os.path.join(out, "pool"), None)]
    planned = []
    for sweep in args.sweeps:
        group = os.path.join(out, "pool_" + sweep.name)
        planned += [("%s=%s" % (sweep.name, format_value(v)),
                     os.path.join(group, sweep.directory(v)), group, sweep) for v in sweep.values]
    return planned


def simulation_argv(args, group, sweep):
    """run_experiment's command line for one group of protocols."""
    argv = ["--participants", str(args.pool), "--no-baseline", "--engine", args.engine,
            "--seed", str(args.seed), "--waypoints", str(args.waypoints), "--retries",
            str(args.retries), "--out", group]
    argv += ["--scheduler", args.scheduler] if args.scheduler else ["--jobs", str(args.jobs)]
    if args.population:
        argv += ["--population", args.population]
    if args.timeout is not None:
        argv += ["--timeout", format_value(args.timeout)]
    if sweep is not None:
        argv += ["--vary", "%s=%s" % (sweep.name, ",".join(format_value(v)
                                                            for v in sweep.values))]
    return argv


def population_record(args):
    """{path, provenance, fitted_to} of the population the pools are drawn from."""
    path = os.path.abspath(population_path(args.population or ""))
    provenance = population_provenance(path)
    return OrderedDict([("path", path), ("name", args.population or "default"),
                        ("fitted_to", fitted_conditions(provenance, path)),
                        ("provenance", provenance)])


def header_markdown(args, population, commit, pool_commits=()):
    """power.md's opening: what was simulated, from which population, on which engine, at
    which commits (``pool_commits``, the pools'; ``commit``, the estimate's)."""
    provenance = population["provenance"]
    if population["fitted_to"]:
        described = ("fitted to the paper's %s by calibrate_population (objective %s, %s "
                     "participants an evaluation, %s; fit at commit %s)" % (
                         " and ".join(population["fitted_to"]),
                         provenance.get("objective_value", "?"),
                         provenance.get("participants_per_evaluation", "?"),
                         provenance.get("search", "search unknown"),
                         str(provenance.get("commit", "?"))[:12]))
    else:
        described = ("**not a fitted population**: its ranges were not fitted to the paper, "
                     "so the power below describes those ranges, not a population calibrated "
                     "on people")
    return "\n".join([
        "# Power of a human study: CAA-MI against MI", "",
        "- Population: %s (%s), %s." % (population["name"], population["path"], described),
        "- Pools: %d simulated participants per protocol, each under both controllers, on the "
        "%s engine (run_experiment, base seed %d), simulated at commit %s; the power "
        "estimated at commit %s." % (args.pool, args.engine, args.seed,
                                     ", ".join(pool_commits) or "unknown", commit),
        "- Power: %d resamples of n participants per study size, drawn from the pool with "
        "replacement (seed %d); a pool much smaller than n stands in for the population "
        "with fewer distinct people than the study would have." % (
            args.resamples, args.power_seed),
        "- A simulated operator has no fatigue, learning or trust, and its population is the "
        "fit's: the power is of the simulated population, a plan for a human study, not its "
        "result.", ""]) + "\n"


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def simulate(args, planned, task):
    """Run each group's simulations; (status, [failed group]) with status 0, 1 (some trials
    failed), 2 (run_experiment refused) or 130 (interrupted)."""
    groups = OrderedDict((group, sweep) for _, _, group, sweep in planned)
    failed = []
    for k, (group, sweep) in enumerate(groups.items(), start=1):
        print("%s: pool %d of %d: %s" % (PROG, k, len(groups), "%s = %s" % (
            sweep.name, ", ".join(format_value(v) for v in sweep.values)) if sweep else
            "the default protocol"), flush=True)
        status = run_experiment.main(simulation_argv(args, group, sweep), task=task)
        if status in (2, 130):
            return status, failed
        if status != 0:
            failed.append(group)
    return (1 if failed else 0), failed


def estimate(args, planned):
    """[{name, directory, pool, participants, effect, results}] of every protocol with a
    pool of at least 2 participants; protocols without one are named on stderr."""
    from tqdm import tqdm
    estimated = []
    with tqdm(total=len(planned) * len(args.participants), desc="%s: power" % PROG,
              unit="size", file=sys.stderr, disable=None) as bar:
        for name, directory, _, _ in planned:
            try:
                pool = power.pool_from_rows(read_trials_csv(os.path.join(directory,
                                                                         "trials.csv")))
                results = power.resampled_power(pool, args.endpoint, args.participants,
                                                args.resamples, args.alpha, args.power_seed,
                                                progress=bar.update)
            except (OSError, ValueError) as error:
                print("%s: %s: no power estimate: %s" % (PROG, name, error), file=sys.stderr)
                bar.update(len(args.participants))
                continue
            estimated.append(OrderedDict([
                ("name", name), ("directory", directory), ("pool", len(pool)),
                ("simulated_at", simulated_at(directory)),
                ("participants", pool.participants),
                ("effect", power.effect_size(pool, args.endpoint, seed=args.power_seed)),
                ("results", results)]))
    return estimated


def simulated_at(directory):
    """The commits the trials of a run_experiment directory were simulated at (their
    metrics.json's run block), sorted; "unknown" for a trial that does not say."""
    trials = os.path.join(directory, "trials")
    names = sorted(os.listdir(trials)) if os.path.isdir(trials) else []
    return sorted({((read_metrics(os.path.join(trials, name)) or {}).get("run") or {}).get(
        "commit") or "unknown" for name in names})


def write_outputs(args, out, estimated, population, commit):
    """power.csv, power.md, power.json and power.png into ``out``; returns power.md's text."""
    pool_commits = sorted({c for p in estimated for c in p["simulated_at"]})
    markdown = header_markdown(args, population, commit, pool_commits) + power.power_markdown(
        estimated, args.endpoint, args.participants, args.target, args.alpha)
    power.write_power_csv(estimated, os.path.join(out, "power.csv"))
    with open(os.path.join(out, "power.md"), "w", encoding="utf-8") as stream:
        stream.write(markdown)
    record = OrderedDict([
        ("endpoint", args.endpoint), ("sizes", args.participants), ("alpha", args.alpha),
        ("target", args.target), ("resamples", args.resamples), ("engine", args.engine),
        ("commit", commit), ("population", population),
        ("protocols", [OrderedDict((k, v) for k, v in p.items() if k != "participants")
                       for p in estimated])])
    with open(os.path.join(out, "power.json"), "w", encoding="utf-8") as stream:
        json.dump(record, stream, indent=2)
        stream.write("\n")
    power.power_plot(estimated, args.endpoint, os.path.join(out, "power.png"), args.target)
    return markdown


def main(argv=None, task=run_trial_task):
    """Run the plan; see --help. task: the trial task (tests inject a fake)."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    wall_start = time.monotonic()
    out = os.path.abspath(args.out)
    try:
        population = population_record(args)
        writable_folder(out, "--out")
    except (PopulationError, ExperimentError, ValueError) as error:
        print("%s: error: %s" % (PROG, error), file=sys.stderr)
        return 2
    if not population["fitted_to"]:
        print("%s: warning: the population %s was not fitted to the paper (see "
              "calibrate_population): the power is of its hand-set ranges" % (
                  PROG, population["path"]), file=sys.stderr)
    planned = protocols(args, out)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        status, failed = simulate(args, planned, task)
        if status in (2, 130):
            if status == 130:
                print("%s: interrupted after %s: the finished trials are kept under %s; run "
                      "the same command again to resume" % (
                          PROG, clock(time.monotonic() - wall_start), out), file=sys.stderr)
            return status
        estimated = estimate(args, planned)
    except KeyboardInterrupt:
        print("%s: interrupted while estimating: the simulations are finished and kept; run "
              "the same command again to estimate" % PROG, file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    if not estimated:
        print("%s: error: no protocol has a pool of 2 participants with both controllers"
              % PROG, file=sys.stderr)
        return 1
    markdown = write_outputs(args, out, estimated, population, workspace_commit())
    print(markdown)
    print("files: %s/{%s}; wall time %s" % (out, ", ".join(FILES),
                                            clock(time.monotonic() - wall_start)))
    if failed:
        print("%s: some trials failed in %s (see their summary.md): the pools there are "
              "smaller" % (PROG, ", ".join(failed)), file=sys.stderr)
        return 1
    return 0
