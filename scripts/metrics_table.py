#!/usr/bin/env python3
"""Regenerate docs/reference/metrics.md's tables of the metrics from their registry.

The names, units, types and meanings of metrics.json's keys, the NASA-TLX metrics and the
columns of trials.csv come from caa_mi_experiment.metric_registry and
caa_mi_experiment.analysis.rows; this writes them between the page's markers, so that the
docs name no metric the code does not have. ``--check`` only says whether the page is
current (a unit test runs it).
"""
import argparse
import os
import sys

from generated_section import replace_section, section_matches

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAGE = os.path.join(ROOT, "docs", "reference", "metrics.md")
BEGIN = ("<!-- The tables below are written by scripts/metrics_table.py from "
         "caa_mi_experiment.metric_registry: do not edit them by hand. -->")
END = "<!-- End of the generated tables. -->"


def _importable():
    """The packages' source spaces, for a shell that sourced no workspace."""
    for package in ("caa_mi", "caa_mi_experiment"):
        path = os.path.join(ROOT, "src", package, "src")
        if path not in sys.path:
            sys.path.insert(0, path)


def _rows(metrics):
    lines = ["| key | meaning | unit | type |", "|---|---|---|---|"]
    for m in metrics:
        unit = "fraction (shown in %)" if m.unit == "%" else m.unit
        lines.append("| `%s` | %s | %s | %s |" % (m.name, m.meaning, unit, m.type.__name__))
    return lines


def render():
    """The generated markdown: metrics.json's keys, the TLX metrics, trials.csv's columns."""
    _importable()
    from caa_mi_experiment.analysis.rows import TRIAL_COLUMNS
    from caa_mi_experiment.metric_registry import TLX_METRICS, TRIAL_METRICS
    lines = ["**metrics.json**, in its order (any value may also be `null`: unknown):", ""]
    lines += _rows(TRIAL_METRICS)
    lines += ["", "With `analyze --tlx TLX.csv`, per participant and controller:", ""]
    lines += _rows(TLX_METRICS)
    lines += ["", "**trials.csv**'s columns, in order: %s (`order`: the trial's place in the "
              "participant's session; `bag`: its bag, relative to the folder)."
              % ", ".join("`%s`" % c for c in TRIAL_COLUMNS)]
    return "\n".join(lines) + "\n"


def main(argv=None):
    """Command line; see --help."""
    parser = argparse.ArgumentParser(prog="scripts/metrics_table.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="only check that the page is current (exit 1 if not)")
    args = parser.parse_args(argv)
    body = render()
    if args.check:
        if section_matches(PAGE, BEGIN, END, body):
            return 0
        print("metrics_table: %s is not what the registry gives: run scripts/metrics_table.py"
              % PAGE, file=sys.stderr)
        return 1
    changed = replace_section(PAGE, BEGIN, END, body)
    print("metrics_table: %s %s" % (PAGE, "rewritten" if changed else "unchanged"),
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
