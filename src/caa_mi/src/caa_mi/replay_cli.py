"""``rosrun caa_mi mi_replay``: what would (CAA-)MI have decided on recorded data?"""
import argparse
import csv
import dataclasses
import sys

from caa_mi.bag_io import is_bag
from caa_mi.controller import ControllerParameters
from caa_mi.csv_io import escaped
from caa_mi.fuzzy import CAA_MI_RULE_BASE, MI_RULE_BASE, RuleBaseError, load_rule_base
from caa_mi.replay import (DEFAULT_BAG_TOPICS, FUZZY_COLUMNS, SERIES_OUTPUT_COLUMNS,
                           ReplayInputError, format_number, read_bag_series, read_series_csv,
                           replay_fuzzy, replay_series)

EXIT_BAD_INPUT = 2


def _parameter(text):
    name, sep, value = text.partition("=")
    fields = {f.name: f.type for f in dataclasses.fields(ControllerParameters)}
    if not sep or name not in fields:
        raise argparse.ArgumentTypeError("expected NAME=VALUE with NAME one of %s"
                                         % ", ".join(fields))
    try:
        return name, (int if fields[name] in (int, "int") else float)(value)
    except ValueError:
        raise argparse.ArgumentTypeError("%s: %r is not a number" % (name, value)) from None


def _topic(text):
    key, sep, name = text.partition("=")
    if not sep or key not in DEFAULT_BAG_TOPICS:
        raise argparse.ArgumentTypeError("expected KEY=TOPIC with KEY one of %s"
                                         % ", ".join(DEFAULT_BAG_TOPICS))
    return key, name


def build_parser():
    """The command line of mi_replay."""
    parser = argparse.ArgumentParser(
        prog="mi_replay",
        description="Re-run the MI / CAA-MI controller on recorded data and write CSV to "
                    "stdout. IN is a fuzzy-only CSV (with --fuzzy-only; header %s), a 5 Hz time "
                    "series CSV (header t,v_expert,v_cmd,goal_active,loa,availability; "
                    "availability empty = unknown) or a rosbag recorded by this system."
                    % ",".join(FUZZY_COLUMNS),
        epilog="Exit status: 0 on success, 2 on bad input (the message names the line and "
               "column).")
    parser.add_argument("input", metavar="IN", help="CSV file or rosbag")
    parser.add_argument("--rule-base", default=CAA_MI_RULE_BASE,
                        help="caa_mi, mi or the path of an FLL file (default: caa_mi)")
    parser.add_argument("--fallback-rule-base", default=MI_RULE_BASE,
                        help="rule base used while availability is unknown (default: mi)")
    parser.add_argument("--fuzzy-only", action="store_true",
                        help="evaluate each row of IN on its own: no averaging, no lockout")
    parser.add_argument("--param", action="append", type=_parameter, default=[],
                        metavar="NAME=VALUE",
                        help="override a controller parameter, e.g. lockout_duration=5 "
                             "(repeatable)")
    parser.add_argument("--topic", action="append", type=_topic, default=[], metavar="KEY=TOPIC",
                        help="bag topic for KEY (%s), e.g. v_cmd=/husky/cmd_vel"
                             % ", ".join("%s=%s" % kv for kv in DEFAULT_BAG_TOPICS.items()))
    return parser


def _note(message):
    print("mi_replay: note: %s" % message, file=sys.stderr)


def run(args, out):
    """Run mi_replay with parsed ``args``, writing CSV to ``out``."""
    rule_base = load_rule_base(args.rule_base)
    # Everything is read and checked before the first line is written, so a bad row
    # never leaves a truncated CSV behind.
    if args.fuzzy_only:
        results = list(replay_fuzzy(args.input, rule_base, note=_note))
        header = list(results[0][0]) + ["output", "rule", "switch"]
        rows = [list(row.values()) + [format_number(r.output), str(r.rule), format_number(r.switch)]
                for row, r in results]
    else:
        parameters = ControllerParameters(**dict(args.param)).validate()
        fallback = load_rule_base(args.fallback_rule_base)
        if is_bag(args.input):
            inputs = read_bag_series(args.input, rate=parameters.rate, topics=dict(args.topic))
        else:
            inputs = read_series_csv(args.input)
        header = SERIES_OUTPUT_COLUMNS
        rows = [row.cells() for row in replay_series(inputs, rule_base, fallback, parameters)]
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(escaped(row) for row in rows)


def main(argv=None):
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        run(args, sys.stdout)
    except (ReplayInputError, RuleBaseError, ValueError) as error:
        sys.stdout.flush()
        print("mi_replay: error: %s" % error, file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # e.g. piped into head
        return 0
    return 0
