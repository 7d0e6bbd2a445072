"""``rosrun caa_mi_experiment analyze``: the analysis of a set of trial bags, the paper's table.

Reads each bag with :func:`caa_mi_experiment.trial_bag.read_trial_bag`, computes its metrics, and
writes DIR/trials.csv (one row per trial), DIR/summary.md (the paper's table beside the
paper's figures, and the paired tests), DIR/summary.json and DIR/box_<metric>.png; the
statistics are :mod:`caa_mi_experiment.analysis`'. Simulated and human bags are analysed alike.
"""
import argparse
import os
import sys

from caa_mi.yaml_file import read_yaml_file
from caa_mi_experiment.analysis.report import summary_markdown, write_report
from caa_mi_experiment.analysis.rows import order_by_start, read_info_csv, read_tlx_csv, trial_row
from caa_mi_experiment.analysis.stats import summarize
from caa_mi_experiment.metrics import compute_metrics
from caa_mi_experiment.trial_bag import TrialBagError, read_trial_bag
from caa_mi_experiment.trial import OPERATOR_HUMAN, OPERATOR_SIMULATED, fitted_conditions

EXIT_BAD_INPUT = 2
PROG = "analyze"


def build_parser():
    """The command line of analyze."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Analyse a set of trials from their bags (simulated or human: the same "
                    "code): one row of metrics per trial in DIR/trials.csv; the paper's "
                    "table (completion time, LOA and AI switches, secondary task, ...: mean "
                    "and SD per controller beside the paper's figures) with Wilcoxon "
                    "signed-rank and paired t-tests of CAA-MI against MI in DIR/summary.md "
                    "and DIR/summary.json; a box plot per metric in DIR/box_<metric>.png. "
                    "An interrupted trial is analysed as far as its bag goes, flagged "
                    "(complete false) and left out of the statistics.",
        epilog="Participant and controller come from each bag's trial/info unless --info "
               "names the bag. A trial's order comes from --info, else from the start "
               "stamps of the participant's trials when they are wall-clock times (a "
               "simulated trial's sim time says nothing about order), else it is empty. "
               "Exit status: 0 on success, 2 on a bag that cannot be analysed (unless "
               "--skip-bad), a malformed --info or --tlx file, or an output that cannot be "
               "written; each error is one line on stderr.")
    parser.add_argument("bags", metavar="BAG", nargs="+", help="trial bags (rosbag 2.0)")
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="directory for trials.csv, summary.md, summary.json and the "
                             "plots (made when missing)")
    parser.add_argument("--tlx", metavar="TLX.csv",
                        help="raw NASA-TLX ratings: participant, controller, mental, "
                             "physical, temporal, performance, effort, frustration (0-100 "
                             "each); adds the raw TLX and frustration to the table")
    parser.add_argument("--info", metavar="INFO.csv",
                        help="CSV with columns bag, participant, controller[, order]: "
                             "overrides what the named bags' trial/info says (bag paths "
                             "relative to the CSV's directory, else to the current one)")
    parser.add_argument("--population", metavar="FILE",
                        help="the simulated population the bags were drawn from (an "
                             "experiment's population.yaml): its provenance's fitted_to "
                             "labels the paper's rows fitted or predicted; without it every "
                             "row is a comparison")
    parser.add_argument("--skip-bad", action="store_true",
                        help="skip a bag that cannot be analysed, with a warning, instead "
                             "of stopping")
    return parser


def _fail(message):
    print("%s: error: %s" % (PROG, message), file=sys.stderr)
    return EXIT_BAD_INPUT


def _warn(message):
    print("%s: warning: %s" % (PROG, message), file=sys.stderr)


def _info_index(info_path):
    """{realpath of the bag: info row} from the --info CSV."""
    base = os.path.dirname(os.path.abspath(info_path))
    index = {}
    for row in read_info_csv(info_path):
        bag = os.path.expanduser(row["bag"])
        candidates = [bag] if os.path.isabs(bag) else [os.path.join(base, bag), bag]
        path = next((c for c in candidates if os.path.exists(c)), candidates[0])
        index[os.path.realpath(path)] = row
    return index


def _fitted_to(path):
    """The conditions the population file at ``path`` was fitted to (None: none)."""
    data = read_yaml_file(path, ValueError)
    if not isinstance(data, dict):
        raise ValueError("%s: not a population file (a mapping of parameter ranges)" % path)
    return fitted_conditions(data.get("provenance"), path)


def _data_label(operators):
    if operators == {OPERATOR_SIMULATED}:
        return "sim"
    if operators == {OPERATOR_HUMAN}:
        return "human"
    return "data"


def main(argv=None):
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        info = _info_index(args.info) if args.info else {}
        tlx = read_tlx_csv(args.tlx) if args.tlx else None
        fitted_to = _fitted_to(args.population) if args.population else None
    except ValueError as error:
        return _fail(error)

    seen, trials, used_info = {}, [], set()
    for bag in args.bags:
        real = os.path.realpath(bag)
        if real in seen:
            return _fail("%s: given twice (also as %s)" % (bag, seen[real]))
        seen[real] = bag
        try:
            record = read_trial_bag(bag)
        except TrialBagError as error:
            if args.skip_bad:
                _warn("skipping: %s" % error)
                continue
            return _fail(error)
        metrics = compute_metrics(record)
        override = info.get(real)
        if override is not None:
            used_info.add(real)
            metrics["participant"] = override["participant"]
            metrics["controller"] = override["controller"]
        if not metrics["complete"]:
            _warn("%s: the trial was %s after %.1f s; analysed as far as the bag goes and "
                  "left out of the statistics" % (bag, metrics["outcome"],
                                                  metrics["completion_time_s"]))
        trials.append((bag, real, record, metrics, override))
    for real, row in info.items():
        if real not in used_info and real not in seen:
            _warn("%s: line %d names %s, which is not among the bags given"
                  % (args.info, row["line"], row["bag"]))
    if not trials:
        return _fail("no bag could be analysed")

    stamped = order_by_start(
        [(real, m["participant"], m["controller"], record.info_time)
         for _, real, record, m, _ in trials])
    rows = []
    for bag, real, _, metrics, override in trials:
        order = override["order"] if override and override["order"] else stamped[real]
        rows.append(trial_row(metrics, order=order, bag=bag))

    summary = summarize(rows, tlx=tlx, fitted_to=fitted_to)
    label = _data_label({m["operator"] for _, _, _, m, _ in trials})
    out = args.out
    try:
        os.makedirs(out, exist_ok=True)
        plots = write_report(out, rows, summary_markdown(summary, label=label), summary, tlx=tlx)
    except OSError as error:
        return _fail("%s: cannot write: %s" % (error.filename or out, error.strerror))
    excluded = len(summary["excluded"])
    print("%s: %d trials (%d excluded: incomplete or starved) -> %s: trials.csv, summary.md, "
          "summary.json, %d box plots" % (PROG, len(rows), excluded, out, len(plots)))
    return 0
