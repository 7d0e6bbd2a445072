"""``rosrun caa_mi_sim bench_equivalence``: do the two engines give the same experiment?

Runs the same experiment (run_experiment: --participants N, both controllers, one seed per
participant, no baselines) on the ROS engine and on the lockstep engine, one after the
other with the same --jobs, then compares the engines per controller on the metrics the
issue names: completion time, LOA switches, AI switches, AI switches to teleop while the
operator is away, time in autonomy and secondary-task correct answers. The engines agree on
a metric when a two-sided permutation test of the difference in means (the two engines'
trials as independent samples, scipy.stats.permutation_test) gives p > --alpha and the
lockstep mean is within --tolerance of the ROS engine's (relative; both means 0 agree).
Also prints each experiment's wall time and CPU (every process under it, as bench_trial
measures them) and lockstep's against the ROS engine's, the same participants in one run.

Writes OUT/ros and OUT/lockstep (each a run_experiment output) and OUT/equivalence.md;
exit status 0 whether or not the engines agree (the table says), 1 when an experiment
could not run.
"""
import argparse
import math
import os
import shutil
import sys
from collections import OrderedDict

import numpy as np

from caa_mi.bench_figures import add_json_option, write_figures
from caa_mi_experiment.analysis.rows import read_trials_csv
from caa_mi_experiment.trial import CAA_MI, MI
from caa_mi_sim.bench_trial import run_measured
from caa_mi_sim.run_trial import ENGINES

CONTROLLERS = (MI, CAA_MI)
#: (trials.csv column, label): the metrics on which the engines must agree.
METRICS = (("completion_time_s", "completion time (s)"), ("loa_switches", "LOA switches"),
           ("ai_switches", "AI switches"),
           ("ai_switches_to_teleop_unavailable", "AI switches to teleop, operator away"),
           ("time_autonomy_s", "time in autonomy (s)"),
           ("secondary_correct", "secondary-task correct answers"))
ALPHA = 0.05
TOLERANCE = 0.10
RESAMPLES = 9999


def _difference_in_means(x, y, axis=-1):
    return np.mean(x, axis=axis) - np.mean(y, axis=axis)


def permutation_p(a, b, seed=0, paired=False):
    """Two-sided permutation test p of the difference in means of samples ``a`` and ``b``
    (independent; with ``paired``, a[i] and b[i] a pair, swapped within pairs); 1.0 when
    every value is the same (no permutation can differ)."""
    from scipy.stats import permutation_test
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if np.all(np.concatenate([a, b]) == a[0]):
        return 1.0
    result = permutation_test((a, b), _difference_in_means, vectorized=True,
                              permutation_type="samples" if paired else "independent",
                              alternative="two-sided", n_resamples=RESAMPLES,
                              random_state=seed)
    return float(result.pvalue)


def relative_difference(lockstep, ros):
    """(lockstep - ros) / |ros|; 0 when both are 0, inf when only ros is."""
    if ros == 0:
        return 0.0 if lockstep == 0 else math.inf
    return (lockstep - ros) / abs(ros)


def compare(values, alpha=ALPHA, tolerance=TOLERANCE):
    """One metric of one controller: ``values`` {engine: [trial values]} ->
    {ros_mean, ros_sd, lockstep_mean, lockstep_sd, n, relative, p, agree}."""
    ros, lockstep = (np.asarray(values[e], dtype=float) for e in ENGINES)
    if len(ros) < 2 or len(lockstep) < 2:
        raise ValueError("need at least 2 trials per engine, have %d and %d"
                         % (len(ros), len(lockstep)))
    relative = relative_difference(lockstep.mean(), ros.mean())
    p = permutation_p(lockstep, ros)
    return OrderedDict([("ros_mean", float(ros.mean())), ("ros_sd", float(ros.std(ddof=1))),
                        ("lockstep_mean", float(lockstep.mean())),
                        ("lockstep_sd", float(lockstep.std(ddof=1))),
                        ("n", [len(ros), len(lockstep)]), ("relative", relative), ("p", p),
                        ("agree", bool(p > alpha and abs(relative) <= tolerance))])


def metric_values(rows, controller, metric):
    """The values of ``metric`` over the complete trials of ``controller`` in ``rows``."""
    return [row[metric] for row in rows if row["controller"] == controller
            and row.get("complete") and row.get(metric) is not None]


def compare_experiments(directories, alpha=ALPHA, tolerance=TOLERANCE):
    """{controller: {metric: compare(...)}} from the trials.csv of each engine's experiment
    directory ({engine: path})."""
    rows = {engine: read_trials_csv(os.path.join(path, "trials.csv"))
            for engine, path in directories.items()}
    return OrderedDict(
        (controller, OrderedDict(
            (metric, compare({e: metric_values(rows[e], controller, metric) for e in ENGINES},
                             alpha, tolerance))
            for metric, _ in METRICS))
        for controller in CONTROLLERS)


def _percent(relative):
    return "n/a" if math.isinf(relative) else "%+.1f%%" % (100 * relative)


def comparison_markdown(comparison, alpha=ALPHA, tolerance=TOLERANCE):
    """The comparison as a Markdown table, and a line saying whether every metric agrees."""
    lines = ["| controller | metric | ROS mean (SD) | lockstep mean (SD) | difference | "
             "permutation p | agree |", "|---|---|---|---|---|---|---|"]
    labels = dict(METRICS)
    for controller, metrics in comparison.items():
        for metric, c in metrics.items():
            lines.append("| %s | %s | %.2f (%.2f) | %.2f (%.2f) | %s | %.3f | %s |" % (
                controller, labels[metric], c["ros_mean"], c["ros_sd"], c["lockstep_mean"],
                c["lockstep_sd"], _percent(c["relative"]), c["p"],
                "yes" if c["agree"] else "**no**"))
    lines.append("")
    lines.append("Agreement (p > %g and means within %g%%): %s" % (
        alpha, 100 * tolerance, agreement(comparison)))
    return "\n".join(lines) + "\n"


def agreement(comparison, labels=None):
    """"every metric", or "not on" the comparisons that disagree, each named by the keys
    down to it (controller and metric here; bench_real_time_factor's factor first), the
    metric by its label in ``labels`` (default: this benchmark's METRICS)."""
    labels = dict(METRICS) if labels is None else labels

    def failed(node, path):
        if "agree" in node:
            return [] if node["agree"] else [" ".join(path[:-1] + [labels[path[-1]]])]
        return [name for key, child in node.items() for name in failed(child, path + [key])]
    names = failed(comparison, [])
    return "every metric" if not names else "not on " + "; ".join(names)


def parse_args(argv):
    """The command line; see --help."""
    parser = argparse.ArgumentParser(
        prog="bench_equivalence", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Example: rosrun caa_mi_sim bench_equivalence --participants 10 --jobs 2")
    parser.add_argument("--participants", type=int, default=10, metavar="N",
                        help="participants, i.e. seeds per controller (default 10)")
    parser.add_argument("--jobs", type=int, default=2, metavar="N",
                        help="run_experiment's --jobs for both engines (default 2)")
    parser.add_argument("--seed", type=int, default=1, help="run_experiment's base --seed")
    parser.add_argument("--waypoints", type=int, default=0, metavar="N",
                        help="run_experiment's --waypoints (default 0: all)")
    parser.add_argument("--timeout", type=float, default=None, metavar="SIM_S",
                        help="run_experiment's --timeout (default: its own)")
    parser.add_argument("--population", metavar="FILE|NAME",
                        help="run_experiment's --population for both engines (default: its "
                             "own, the fitted one)")
    parser.add_argument("--alpha", type=float, default=ALPHA,
                        help="the engines agree when p > ALPHA (default %g)" % ALPHA)
    parser.add_argument("--tolerance", type=float, default=TOLERANCE,
                        help="... and the means differ by at most this fraction of the ROS "
                             "engine's (default %g)" % TOLERANCE)
    parser.add_argument("--out", default="/tmp/caa_mi_bench_equivalence", metavar="DIR",
                        help="where both experiments go (default %(default)s); emptied first")
    parser.add_argument("--compare-only", action="store_true",
                        help="run nothing: compare the experiments already in --out")
    add_json_option(parser)
    args = parser.parse_args(argv)
    for ok, message in ((args.participants >= 2, "--participants must be >= 2"),
                        (args.jobs >= 1, "--jobs must be >= 1"),
                        (0 < args.alpha < 1, "--alpha must be in (0, 1)"),
                        (args.tolerance >= 0, "--tolerance must be >= 0")):
        if not ok:
            parser.error(message)
    return args


def _run_experiments(args, directories):
    """Run both experiments; {engine: {wall_s, cpu_s}}, or None when one failed."""
    figures = OrderedDict()
    for engine in ENGINES:
        out = directories[engine]
        shutil.rmtree(out, ignore_errors=True)
        command = ["rosrun", "caa_mi_sim", "run_experiment", "--engine", engine,
                   "--participants", str(args.participants), "--jobs", str(args.jobs),
                   "--seed", str(args.seed), "--waypoints", str(args.waypoints),
                   "--no-baseline", "--retries", "0", "--out", out]
        if args.timeout is not None:
            command += ["--timeout", str(args.timeout)]
        if args.population:
            command += ["--population", args.population]
        print("bench_equivalence: %s" % " ".join(command), flush=True)
        status, wall, by_name = run_measured(command)
        if status != 0:
            print("bench_equivalence: run_experiment --engine %s exited with %d; see %s"
                  % (engine, status, out), file=sys.stderr)
            return None
        figures[engine] = {"wall_s": wall, "cpu_s": sum(by_name.values())}
        print("%s engine: wall %.0f s, CPU %.0f s" % (engine, wall, figures[engine]["cpu_s"]),
              flush=True)
    return figures


def main(argv=None):
    """Run the benchmark; see --help."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    out = os.path.abspath(args.out)
    directories = OrderedDict((engine, os.path.join(out, engine)) for engine in ENGINES)
    figures = OrderedDict()
    if not args.compare_only:
        os.makedirs(out, exist_ok=True)
        cost = _run_experiments(args, directories)
        if cost is None:
            return 1
        figures["cost"] = cost
        ratio = {key: cost["lockstep"][key] / cost["ros"][key] for key in ("wall_s", "cpu_s")}
        figures["lockstep_against_ros"] = ratio
    try:
        comparison = compare_experiments(directories, args.alpha, args.tolerance)
    except (OSError, ValueError) as error:
        print("bench_equivalence: error: %s" % error, file=sys.stderr)
        return 1
    markdown = comparison_markdown(comparison, args.alpha, args.tolerance)
    if "cost" in figures:
        markdown += ("\nThe same %d participants x 2 controllers with --jobs %d, one run: "
                     "wall %.0f s on ros, %.0f s on lockstep (%.2f); CPU %.0f s and %.0f s "
                     "(%.2f)\n" % (args.participants, args.jobs, cost["ros"]["wall_s"],
                                   cost["lockstep"]["wall_s"], ratio["wall_s"],
                                   cost["ros"]["cpu_s"], cost["lockstep"]["cpu_s"],
                                   ratio["cpu_s"]))
    with open(os.path.join(out, "equivalence.md"), "w", encoding="utf-8") as stream:
        stream.write("# The lockstep engine against the ROS engine\n\n" + markdown)
    print(markdown, end="")
    pairs = [c for m in comparison.values() for c in m.values()]
    figures.update(participants=args.participants, jobs=args.jobs, comparison=comparison,
                   agreement=agreement(comparison), compared=len(pairs),
                   agreeing=sum(c["agree"] for c in pairs), min_p=min(c["p"] for c in pairs))
    write_figures(args.json, figures)
    return 0
