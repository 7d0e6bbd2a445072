"""``rosrun caa_mi_sim bench_real_time_factor``: does a result depend on the machine's speed?

Runs the same experiment (run_experiment on the ROS engine: --participants N, both
controllers, one seed per participant, no baselines) once per real-time factor (default 1,
3 and 0, i.e. flat out), one after the other with the same --jobs, then compares each
factor's trials with the first factor's, per controller, on AI switches, LOA switches and
completion time. A factor agrees with the first on a metric when a two-sided paired
permutation test of the difference in means (the same participant and seed under both
factors a pair, scipy.stats.permutation_test) gives p > --alpha and its mean is within
--tolerance of the first factor's (relative; both means 0 agree). Also prints each run's
wall time and the real-time factor its trials achieved (min, median, max), and how many
trials run_experiment flagged starved (a node fell behind its rate in sim time), redid and
gave up on. A starved trial is never compared: a factor whose runs leave fewer than 2
unstarved pairs with the first's under a controller is reported as left out, as when its
run_experiment failed (every trial starving, flat out on a small machine).

Writes OUT/rtf_X for each factor X (each a run_experiment output) and
OUT/real_time_factor.md; exit status 0 whether or not the factors agree (the table says),
1 when the first factor's experiment could not run or nothing could be compared.
"""
import argparse
import json
import os
import shutil
import sys
from collections import OrderedDict

import numpy as np

from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi_experiment.analysis.rows import read_trials_csv
from caa_mi_sim.bench_equivalence import ALPHA, CONTROLLERS, _percent
from caa_mi_sim.bench_equivalence import agreement as equivalence_agreement
from caa_mi_sim.bench_equivalence import permutation_p, relative_difference
from caa_mi_sim.bench_trial import run_measured
from caa_mi_sim.experiment import format_value

#: (trials.csv column, label): the metrics the issue names.
METRICS = (("ai_switches", "AI switches"), ("loa_switches", "LOA switches"),
           ("completion_time_s", "completion time (s)"))
FACTORS = (1.0, 3.0, 0.0)
TOLERANCE = 0.15


def factor_name(factor):
    """A real-time factor as the tables and directories write it: 0 is "flat out"."""
    return "flat out (0)" if factor == 0 else format_value(factor)


def paired_values(reference_rows, other_rows, controller, metric):
    """The values of ``metric`` under ``controller`` in both experiments, paired by
    (participant, seed): (reference list, other list), the complete trials of both that did
    not starve only."""
    def by_pair(rows):
        return {(row["participant"], row["seed"]): row[metric] for row in rows
                if row["controller"] == controller and row.get("complete")
                and row.get("starved") is not True and row.get(metric) is not None}
    reference, other = by_pair(reference_rows), by_pair(other_rows)
    keys = sorted(set(reference) & set(other))
    return [reference[k] for k in keys], [other[k] for k in keys]


def compare_pairs(reference, other, alpha=ALPHA, tolerance=TOLERANCE):
    """One metric of one controller under two factors, paired samples ->
    {reference_mean, reference_sd, other_mean, other_sd, n, relative, p, agree}."""
    reference, other = np.asarray(reference, dtype=float), np.asarray(other, dtype=float)
    if len(reference) != len(other):
        raise ValueError("paired samples need the same length, have %d and %d"
                         % (len(reference), len(other)))
    if len(reference) < 2:
        raise ValueError("need at least 2 pairs of trials, have %d" % len(reference))
    relative = relative_difference(other.mean(), reference.mean())
    p = permutation_p(other, reference, paired=True)
    return OrderedDict([
        ("reference_mean", float(reference.mean())),
        ("reference_sd", float(reference.std(ddof=1))), ("other_mean", float(other.mean())),
        ("other_sd", float(other.std(ddof=1))), ("n", len(reference)),
        ("relative", relative), ("p", p),
        ("agree", bool(p > alpha and abs(relative) <= tolerance))])


def _read_rows(path):
    """A run's trials.csv rows; none when the run wrote no trials.csv (every trial failed)."""
    csv_path = os.path.join(path, "trials.csv")
    return read_trials_csv(csv_path) if os.path.exists(csv_path) else []


def compare_factors(directories, alpha=ALPHA, tolerance=TOLERANCE):
    """Every factor after the first against the first, from each run's trials.csv
    (``directories``: an ordered {factor: path}): ({factor name: {controller: {metric:
    compare_pairs(...)}}}, {factor name: pairs} of the factors left out, whose finished,
    unstarved trials make fewer than 2 pairs with the first's under a controller)."""
    rows = OrderedDict((factor, _read_rows(path)) for factor, path in directories.items())
    factors = list(rows)
    reference = rows[factors[0]]
    comparison, left_out = OrderedDict(), OrderedDict()
    for factor in factors[1:]:
        pairs = min(len(paired_values(reference, rows[factor], controller, metric)[0])
                    for controller in CONTROLLERS for metric, _ in METRICS)
        if pairs < 2:
            left_out[factor_name(factor)] = pairs
            continue
        comparison[factor_name(factor)] = OrderedDict(
            (controller, OrderedDict(
                (metric, compare_pairs(*paired_values(reference, rows[factor], controller,
                                                      metric), alpha, tolerance))
                for metric, _ in METRICS))
            for controller in CONTROLLERS)
    return comparison, left_out


def achieved_factors(directory):
    """The real-time factor each trial in a run's trials.csv achieved (its metrics.json)."""
    achieved = []
    for row in _read_rows(directory):
        path = os.path.join(directory, os.path.dirname(row["bag"]), "metrics.json")
        try:
            with open(path, encoding="utf-8") as stream:
                value = json.load(stream).get("run", {}).get("real_time_factor_achieved")
        except (OSError, ValueError):
            continue
        if value is not None:
            achieved.append(float(value))
    return achieved


def comparison_markdown(comparison, reference, alpha=ALPHA, tolerance=TOLERANCE):
    """The comparison as a Markdown table, and a line saying whether every metric agrees."""
    lines = ["| factor | controller | metric | at %s: mean (SD) | at factor: mean (SD) | "
             "pairs | difference | paired permutation p | agree |" % factor_name(reference),
             "|---|---|---|---|---|---|---|---|---|"]
    labels = dict(METRICS)
    for factor, controllers in comparison.items():
        for controller, metrics in controllers.items():
            for metric, c in metrics.items():
                lines.append("| %s | %s | %s | %.2f (%.2f) | %.2f (%.2f) | %d | %s | %.3f | %s |"
                             % (factor, controller, labels[metric], c["reference_mean"],
                                c["reference_sd"], c["other_mean"], c["other_sd"], c["n"],
                                _percent(c["relative"]), c["p"],
                                "yes" if c["agree"] else "**no**"))
    lines.append("")
    lines.append("Agreement with real-time factor %s (p > %g and means within %g%%): %s" % (
        factor_name(reference), alpha, 100 * tolerance, agreement(comparison)))
    return "\n".join(lines) + "\n"


def agreement(comparison):
    """"every metric", or "not on" the factors, controllers and metrics that disagree."""
    return equivalence_agreement(comparison, dict(METRICS))


def parse_args(argv):
    """The command line; see --help."""
    parser = argparse.ArgumentParser(
        prog="bench_real_time_factor", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Example: rosrun caa_mi_sim bench_real_time_factor --participants 10 --jobs 2")
    parser.add_argument("--factors", type=float, nargs="+", default=list(FACTORS),
                        metavar="X", help="real-time factors, the first the reference; 0 runs "
                        "flat out (default: %s)" % " ".join(format_value(f) for f in FACTORS))
    parser.add_argument("--participants", type=int, default=10, metavar="N",
                        help="participants, i.e. seeds per controller (default 10)")
    parser.add_argument("--jobs", type=int, default=2, metavar="N",
                        help="run_experiment's --jobs for every factor (default 2)")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="run every factor's trials on the Dask cluster at ADDR "
                             "(tcp://HOST:8786; run_experiment's --scheduler) instead of --jobs")
    parser.add_argument("--keep", action="store_true",
                        help="keep each factor's finished trials: run_experiment resumes, so "
                             "an interrupted benchmark goes on and a larger --participants "
                             "runs only the new seeds (the wall and CPU figures then cover "
                             "this call's trials only)")
    parser.add_argument("--seed", type=int, default=1, help="run_experiment's base --seed")
    parser.add_argument("--waypoints", type=int, default=0, metavar="N",
                        help="run_experiment's --waypoints (default 0: all)")
    parser.add_argument("--timeout", type=float, default=None, metavar="SIM_S",
                        help="run_experiment's --timeout (default: its own)")
    parser.add_argument("--alpha", type=float, default=ALPHA,
                        help="a factor agrees when p > ALPHA (default %g)" % ALPHA)
    parser.add_argument("--tolerance", type=float, default=TOLERANCE,
                        help="... and its mean differs by at most this fraction of the first "
                             "factor's (default %g)" % TOLERANCE)
    parser.add_argument("--out", default="/tmp/caa_mi_bench_real_time_factor", metavar="DIR",
                        help="where the experiments go (default %(default)s); each factor's "
                             "is emptied first, unless --keep")
    parser.add_argument("--compare-only", action="store_true",
                        help="run nothing: compare the experiments already in --out")
    add_json_option(parser)
    args = parser.parse_args(argv)
    for ok, message in ((len(args.factors) >= 2, "--factors needs at least two factors"),
                        (all(f >= 0 for f in args.factors), "--factors must be >= 0"),
                        (len({format_value(f) for f in args.factors}) == len(args.factors),
                         "--factors: a factor is given twice"),
                        (args.participants >= 2, "--participants must be >= 2"),
                        (args.jobs >= 1, "--jobs must be >= 1"),
                        (0 < args.alpha < 1, "--alpha must be in (0, 1)"),
                        (args.tolerance >= 0, "--tolerance must be >= 0")):
        if not ok:
            parser.error(message)
    return args


def experiment_command(args, factor, out):
    """run_experiment's command line for one factor's experiment into ``out``."""
    command = ["rosrun", "caa_mi_sim", "run_experiment", "--real-time-factor",
               format_value(factor), "--participants", str(args.participants), "--seed",
               str(args.seed), "--waypoints", str(args.waypoints), "--no-baseline", "--out",
               out]
    command += ["--scheduler", args.scheduler] if args.scheduler else ["--jobs",
                                                                       str(args.jobs)]
    if args.timeout is not None:
        command += ["--timeout", str(args.timeout)]
    return command


def _run_experiment(args, factor, out):
    """One factor's experiment: {wall_s, cpu_s, exit_status} (run_experiment's, not 0 when
    a trial failed: one whose every attempt starved, say)."""
    if not args.keep:
        shutil.rmtree(out, ignore_errors=True)
    command = experiment_command(args, factor, out)
    print("bench_real_time_factor: %s" % " ".join(command), flush=True)
    status, wall, by_name = run_measured(command)
    if status != 0:
        print("bench_real_time_factor: run_experiment at real-time factor %s exited with %d;"
              " see %s" % (format_value(factor), status, out), file=sys.stderr)
    return {"wall_s": wall, "cpu_s": sum(by_name.values()), "exit_status": status}


def _run_summary(directory):
    """{trials, starved, achieved {min, median, max}, redone_starved, failed} of one
    factor's run: the trials in its trials.csv and those of them flagged starved, the
    starved attempts that run_experiment redid (summary.json's retried) and the trials that
    never finished (its failed)."""
    achieved = achieved_factors(directory)
    rows = _read_rows(directory)
    try:
        with open(os.path.join(directory, "summary.json"), encoding="utf-8") as stream:
            record = json.load(stream)
    except (OSError, ValueError):
        record = {}
    starved = sum("starved" in reason for trial in record.get("retried", [])
                  for reason in trial["reasons"])
    summary = OrderedDict(trials=len(rows),
                          starved=sum(row.get("starved") is True for row in rows),
                          redone_starved=starved,
                          failed=len(record.get("failed", [])))
    if achieved:
        summary["achieved"] = OrderedDict(min=min(achieved), median=float(np.median(achieved)),
                                          max=max(achieved))
    return summary


def main(argv=None):
    """Run the benchmark; see --help."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    out = os.path.abspath(args.out)
    directories = OrderedDict((factor, os.path.join(out, "rtf_" + format_value(factor)))
                              for factor in args.factors)
    figures = OrderedDict(participants=args.participants, jobs=args.jobs,
                          scheduler=args.scheduler, kept=args.keep,
                          factors=[format_value(f) for f in args.factors], runs=OrderedDict())
    os.makedirs(out, exist_ok=True)
    for factor, directory in directories.items():
        cost = _run_experiment(args, factor, directory) if not args.compare_only else {}
        if factor == args.factors[0] and not _read_rows(directory):
            print("bench_real_time_factor: error: the run at real-time factor %s left no "
                  "trials to compare the others with; see %s" % (format_value(factor),
                                                                 directory), file=sys.stderr)
            return 1
        # Keyed by its directory's name: str.format reads a digit key as a list index.
        figures["runs"][os.path.basename(directory)] = dict(cost, factor=factor,
                                                            **_run_summary(directory))
    try:
        comparison, left_out = compare_factors(directories, args.alpha, args.tolerance)
    except (OSError, ValueError) as error:
        print("bench_real_time_factor: error: %s" % error, file=sys.stderr)
        return 1
    markdown = comparison_markdown(comparison, args.factors[0], args.alpha, args.tolerance) \
        if comparison else ""
    left_out_text = "; ".join("%s (%d unstarved pairs)" % item for item in left_out.items())
    if left_out:
        markdown += "\nLeft out, too few finished trials that did not starve: %s\n" \
            % left_out_text
    markdown += "\nEach run (%d participants x 2 controllers, --jobs %d):\n\n" % (
        args.participants, args.jobs)
    for run in figures["runs"].values():
        achieved = run.get("achieved")
        markdown += ("- real-time factor %s: %s%d trials, achieved %s; %d starved, %d starved "
                     "attempts redone, %d trials failed\n" % (
                         factor_name(run["factor"]),
                         "wall %.0f s, " % run["wall_s"] if "wall_s" in run else "",
                         run["trials"], "%.2f-%.2f (median %.2f)" % (
                             achieved["min"], achieved["max"], achieved["median"])
                         if achieved else "unknown", run["starved"], run["redone_starved"],
                         run["failed"]))
    with open(os.path.join(out, "real_time_factor.md"), "w", encoding="utf-8") as stream:
        stream.write("# The same experiment at several real-time factors\n\n" + markdown)
    print(markdown, end="")
    pairs = [c for controllers in comparison.values() for metrics in controllers.values()
             for c in metrics.values()]
    if not pairs:
        print("bench_real_time_factor: error: no factor could be compared with %s: %s"
              % (factor_name(args.factors[0]), left_out_text), file=sys.stderr)
        return 1
    figures.update(comparison=comparison, agreement=agreement(comparison),
                   compared=len(pairs), agreeing=sum(c["agree"] for c in pairs),
                   min_p=min(c["p"] for c in pairs),
                   max_relative=max(abs(c["relative"]) for c in pairs),
                   left_out=left_out_text or "none")
    write_figures(args.json, figures)
    return 0
