"""``rosrun caa_mi_experiment trial_metrics``: the metrics of one trial from its bag, as JSON."""
import argparse
import json
import sys

from caa_mi_experiment.metrics import compute_metrics
from caa_mi_experiment.trial_bag import TrialBagError, read_trial_bag

EXIT_BAD_INPUT = 2


def build_parser():
    """The command line of trial_metrics."""
    parser = argparse.ArgumentParser(
        prog="trial_metrics",
        description="Compute the metrics of one trial from the bag it recorded (simulated or "
                    "human: the same code) and print them as JSON: outcome, completion time, "
                    "waypoints, LOA switches by initiator, time in each LOA, collisions, path "
                    "length, secondary-task answers, time unavailable, the degradation "
                    "windows and the controller's tick rate. Times are sim-time seconds; "
                    "instants are relative to the trial's start.",
        epilog="Exit status: 0 on success, 2 when the bag cannot be analysed (the message "
               "says why and what to do, e.g. rosbag reindex) or an output cannot be written.")
    parser.add_argument("bag", metavar="BAG", help="the trial's bag (rosbag 2.0)")
    parser.add_argument("--out", metavar="FILE", help="also write the metrics to FILE (JSON)")
    parser.add_argument("--timeline", metavar="FILE.png",
                        help="also plot the trial's timeline to FILE.png")
    return parser


def _fail(message):
    print("trial_metrics: error: %s" % message, file=sys.stderr)
    return EXIT_BAD_INPUT


def main(argv=None):
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        record = read_trial_bag(args.bag)
    except TrialBagError as error:
        return _fail(error)
    metrics = compute_metrics(record)
    # allow_nan=False: a NaN would make the file unreadable by strict JSON parsers, so it
    # must fail here rather than downstream.
    text = json.dumps(metrics, indent=2, allow_nan=False)
    if args.out:
        try:
            with open(args.out, "w", encoding="utf-8") as stream:
                stream.write(text + "\n")
        except OSError as error:
            return _fail("%s: cannot write: %s" % (args.out, error.strerror))
    if args.timeline:
        from caa_mi_experiment.timeline import plot_timeline  # matplotlib only when plotting

        try:
            plot_timeline(record, args.timeline, metrics)
        except OSError as error:
            return _fail("%s: cannot write: %s" % (args.timeline, error.strerror))
    print(text)
    return 0
