"""summary.md and summary.json: a :func:`caa_mi_experiment.analysis.stats.summarize` as
Markdown (the paper's table beside the paper's figures, then the tests) and as strict JSON;
and :func:`write_report`, the files of a report that analyze and run_experiment both write."""
import json
import math
import os

from caa_mi_experiment.analysis.plots import box_plots
from caa_mi_experiment.analysis.rows import (BASELINE, CAA_MI, CONDITIONS, CONTROLLER_LABELS, MI,
                                             write_trials_csv)
from caa_mi_experiment.analysis.stats import PAPER_PARTICIPANTS, number_text


def _check_finite(value, where="summary"):
    """Raise ValueError at a NaN or infinity anywhere in ``value`` (a bug: say it here)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError("%s holds %r" % (where, value))
    if isinstance(value, dict):
        for key, item in value.items():
            _check_finite(item, "%s.%s" % (where, key))
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _check_finite(item, "%s[%d]" % (where, i))


def summary_json(summary):
    """The summary as JSON text (strict: a NaN raises rather than being written)."""
    _check_finite(summary)
    return json.dumps(summary, indent=2, allow_nan=False)


def decimal_text(value, decimals):
    """``value`` with exactly ``decimals`` decimals."""
    return "%.*f" % (decimals, value)


def _mean_sd(stat, decimals, percent):
    if stat is None or stat["mean"] is None:
        return "—"
    unit = "%" if percent else ""
    mean = decimal_text(stat["mean"], decimals) + unit
    sd = "SD undefined" if stat["sd"] is None else decimal_text(stat["sd"], decimals) + unit
    return "%s (%s)" % (mean, sd)


def _paper_cell(figure, percent):
    # As published (242, 1.75, 84.2%): the paper's own precision, not the table's.
    if figure is None:
        return "—"
    unit = "%" if percent else ""
    return "%g%s (%g%s)" % (figure["mean"], unit, figure["sd"], unit)


def _p(value):
    if value is None:
        return "undefined"
    return "< 0.001" if value < 0.001 else "%.3f" % value


def _primary_title(summary):
    entry = next((e for e in summary["metrics"] if e["metric"] == summary.get("primary")), None)
    return metric_title(entry) if entry else summary.get("primary")


def metric_title(entry):
    """A summary entry's label with its unit, as the tables name the metric."""
    return entry["label"] + (" (%s)" % entry["unit"] if entry["unit"] else "")


def summary_markdown(summary, label="sim"):
    """The summary as Markdown: the paper's table beside the paper's figures, then the tests.

    label: what the data is, in the column names ("sim" for simulated trials, "human" for
    a person's). Undefined statistics read "undefined" in the table and their reason in
    the tests section.
    """
    n = summary["n_trials"]
    lines = ["# CAA-MI against MI", ""]
    people = len(summary["participants"])
    lines.append("Trials analysed: MI %d, CAA-MI %d, baseline %d; %d participant%s; %d timed "
                 "out (counted). Paired tests: %s." % (
                     n[MI], n[CAA_MI], n[BASELINE], people, "" if people == 1 else "s",
                     summary["n_timed_out"], summary["difference"]))
    if summary["excluded"]:
        lines.append("")
        lines.append("Trials excluded from every statistic (%d):" % len(summary["excluded"]))
        for e in summary["excluded"]:
            lines.append("- %s (participant %s, %s): %s" % (e["bag"] or "(no bag)",
                                                           e["participant"] or "?",
                                                           e["controller"], e["reason"]))
    if summary["ignored"]:
        lines.append("")
        lines.append("Trials of other controllers, not in the table (%d): %s" % (
            len(summary["ignored"]), ", ".join("%s (%s)" % (e["bag"] or "?", e["controller"])
                                               for e in summary["ignored"])))
    if summary["repeated"]:
        lines.append("")
        lines.append("Participants with several trials of one controller (their mean is "
                     "paired): " + ", ".join("%s %s ×%d" % (r["participant"], r["controller"],
                                                           r["trials"])
                                            for r in summary["repeated"]))
    if summary["without_participant"]:
        lines.append("")
        lines.append("%d trials without a participant id are described but not paired."
                     % summary["without_participant"])
    lines += ["", "Primary endpoint: %s. The other metrics are secondary: beside each raw p, "
              "its Holm-adjusted p within that test's family of secondary metrics."
              % _primary_title(summary)]
    lines += ["", "| metric | MI %s mean (SD) | CAA-MI %s mean (SD) | baseline %s | paper MI "
              "| paper CAA-MI | paper baseline | Wilcoxon p | Wilcoxon p, Holm | t-test p "
              "| t-test p, Holm |" % (label, label, label),
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for entry in summary["metrics"]:
        decimals, percent = entry["decimals"], entry["unit"] == "%"
        by = entry["by_controller"]
        paper = entry["paper"]
        cells = [metric_title(entry) + (" (primary)" if entry.get("role") == "primary" else "")]
        cells += [_mean_sd(by.get(c), decimals, percent) for c in CONDITIONS]
        cells += [_paper_cell(paper.get(c), percent) for c in CONDITIONS]
        cells += [_p(entry[test][key]) for test in ("wilcoxon", "ttest")
                  for key in ("p", "p_holm")]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "n per cell: " + "; ".join(
        "%s %s" % (e["label"], "/".join(str(e["by_controller"][c]["n"])
                                        for c in e["by_controller"]))
        for e in summary["metrics"]) + " (MI/CAA-MI[/baseline]).", ""]
    if summary["repeated"]:
        lines += _spread_markdown(summary["metrics"])
    lines += _beside_paper_markdown(summary, label)
    lines += _breakdown_markdown(summary.get("ai_switches_by", []), label)
    lines += ["## Tests (CAA-MI against MI, paired by participant)", ""]
    for entry in summary["metrics"]:
        w, t = entry["wilcoxon"], entry["ttest"]
        parts = ["%d pairs" % entry["n_pairs"]]
        if entry["unpaired_participants"]:
            parts.append("unpaired: " + ", ".join(entry["unpaired_participants"]))
        if w["undefined"]:
            wil = "Wilcoxon " + w["undefined"]
        else:
            wil = ("Wilcoxon W = %s, p = %s (%s), Z = %.2f, r = %.2f (N = %d non-zero "
                   "differences)" % (number_text(w["statistic"]), _p(w["p"]), w["method"],
                                     w["z"], w["r"], w["n_nonzero"]))
        if t["undefined"]:
            tt = "t-test " + t["undefined"]
        else:
            tt = ("t(%d) = %.2f, p = %s, mean difference %.3g (SD %.3g), d_z = %.2f"
                  % (t["df"], t["t"], _p(t["p"]), t["mean_difference"], t["sd_difference"],
                     t["d_z"]))
        lines.append("- %s: %s; %s; %s." % (metric_title(entry), "; ".join(parts), wil, tt))
    lines += ["", "Wilcoxon: scipy.stats.wilcoxon, zero differences dropped; r = Z/sqrt(N) "
              "with Z from the normal approximation. t-test: scipy.stats.ttest_rel; "
              "d_z = mean difference / SD of the differences. SDs are sample SDs (ddof=1)."]
    return "\n".join(lines) + "\n"



def _spread_markdown(entries):
    """Each metric's SD between participants (of their means) beside its SD between a
    participant's replicates (the simulation's own noise), as lines of Markdown."""
    lines = ["## Between participants and between replicates", "",
             "SD of the participants' means, and the pooled SD of each participant's trials "
             "about their own mean (where a participant ran a controller more than once).", "",
             "| metric | MI between participants | MI between replicates | CAA-MI between "
             "participants | CAA-MI between replicates |", "|---|---|---|---|---|"]
    for entry in entries:
        decimals, unit = entry["decimals"], "%" if entry["unit"] == "%" else ""
        cells = [metric_title(entry)]
        for controller in (MI, CAA_MI):
            stat = entry["by_controller"][controller]
            for key in ("sd_participants", "sd_replicates"):
                value = stat.get(key)
                cells.append("—" if value is None else decimal_text(value, decimals) + unit)
        lines.append("| " + " | ".join(cells) + " |")
    return lines + [""]


def _beside_paper_markdown(summary, label):
    """The paper's figures, their 95% intervals and this run's means, as lines of Markdown."""
    rows = summary.get("beside_paper")
    if not rows:
        return []
    fitted = summary.get("fitted_to")
    if fitted:
        intro = ("The simulated population was fitted to the paper's %s column%s only "
                 "(fitted rows); the other rows are predicted with no refit: the "
                 "out-of-sample test." % (" and ".join(CONTROLLER_LABELS[c] for c in fitted),
                                          "" if len(fitted) == 1 else "s"))
    else:
        intro = ("The trials' population was fitted to none of the paper's columns: each row "
                 "is a comparison, neither fitted nor predicted.")
    by_metric = {e["metric"]: e for e in summary["metrics"]}
    lines = ["## Beside the paper's 95% confidence intervals", "",
             intro + " The interval is mean ± t(0.975, %d) SD / √%d over the paper's %d "
             "participants." % (PAPER_PARTICIPANTS - 1, PAPER_PARTICIPANTS,
                                PAPER_PARTICIPANTS), "",
             "| metric | condition | row | paper mean [95%% CI] | %s mean | inside |" % label,
             "|---|---|---|---|---|---|"]
    for row in rows:
        entry = by_metric[row["metric"]]
        decimals, unit = entry["decimals"], "%" if entry["unit"] == "%" else ""
        mean = ("—" if row["mean"] is None
                else decimal_text(row["mean"], decimals) + unit)
        inside = {None: "—", True: "yes", False: "**no**"}[row["inside"]]
        lines.append("| %s | %s | %s | %g%s [%s, %s] | %s | %s |" % (
            metric_title(entry), CONTROLLER_LABELS[row["condition"]], row["role"],
            row["paper_mean"], unit, decimal_text(row["low"], decimals + 1),
            decimal_text(row["high"], decimals + 1), mean, inside))
    return lines + [""]


def _breakdown_markdown(entries, label):
    """The AI switches by direction and by situation, as lines of Markdown (none without)."""
    if not entries:
        return []
    lines = ["## AI switches by direction and situation", "",
             "Mean (SD) per trial. Each AI switch counts once by its direction and once by "
             "the first situation that held when it was made: the laser noise active, the "
             "operator unavailable, the operator driving (the switch left teleop with the "
             "stick asking for motion), else hands off.", "",
             "| by direction, then situation | MI %s | CAA-MI %s |" % (label, label),
             "|---|---|---|"]
    for entry in entries:
        by = entry["by_controller"]
        lines.append("| %s | %s | %s |" % (entry["label"],
                                           _mean_sd(by[MI], entry["decimals"], False),
                                           _mean_sd(by[CAA_MI], entry["decimals"], False)))
    return lines + [""]


def write_report(directory, rows, markdown, record, tlx=None, plots=True):
    """Write a set of trials' report into the existing ``directory``; return the plots' paths.

    The files: trials.csv (the trial rows), summary.md (the text ``markdown``), summary.json
    (``record``: a :func:`caa_mi_experiment.analysis.stats.summarize`, with whatever the
    caller adds, as :func:`summary_json`) and, with plots, box_<metric>.png
    (:func:`caa_mi_experiment.analysis.plots.box_plots`, with tlx the TLX metrics' too).
    An OSError names the file being written, the directory for a plot: a write that fails
    part-way (a full disk) has no file name of its own.
    """
    target = directory
    try:
        target = os.path.join(directory, "trials.csv")
        write_trials_csv(rows, target)
        target = os.path.join(directory, "summary.md")
        with open(target, "w", encoding="utf-8") as stream:
            stream.write(markdown)
        target = os.path.join(directory, "summary.json")
        with open(target, "w", encoding="utf-8") as stream:
            stream.write(summary_json(record) + "\n")
        target = directory
        return box_plots(rows, directory, tlx=tlx) if plots else []
    except OSError as error:
        if error.filename is None:
            error.filename = target
        raise
