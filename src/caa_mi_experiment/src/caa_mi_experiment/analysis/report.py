"""summary.md and summary.json: a :func:`caa_mi_experiment.analysis.stats.summarize` as
Markdown (the paper's table beside the paper's figures, then the tests) and as strict JSON."""
import json
import math

from caa_mi_experiment.analysis.rows import BASELINE, CAA_MI, CONTROLLERS, MI
from caa_mi_experiment.analysis.stats import number_text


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
        lines.append("Incomplete trials, excluded from every statistic (%d):"
                     % len(summary["excluded"]))
        for e in summary["excluded"]:
            lines.append("- %s (participant %s, %s)" % (e["bag"] or "(no bag)",
                                                       e["participant"] or "?",
                                                       e["controller"]))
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
    lines += ["", "| metric | MI %s mean (SD) | CAA-MI %s mean (SD) | baseline %s | paper MI "
              "| paper CAA-MI | paper baseline | Wilcoxon p | t-test p |" % (label, label, label),
              "|---|---|---|---|---|---|---|---|---|"]
    for entry in summary["metrics"]:
        decimals, percent = entry["decimals"], entry["unit"] == "%"
        by = entry["by_controller"]
        paper = entry["paper"]
        cells = [metric_title(entry)]
        cells += [_mean_sd(by.get(c), decimals, percent) for c in CONTROLLERS]
        cells += [_paper_cell(paper.get(c), percent) for c in CONTROLLERS]
        cells += [_p(entry["wilcoxon"]["p"]), _p(entry["ttest"]["p"])]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "n per cell: " + "; ".join(
        "%s %s" % (e["label"], "/".join(str(e["by_controller"][c]["n"])
                                        for c in e["by_controller"]))
        for e in summary["metrics"]) + " (MI/CAA-MI[/baseline]).", ""]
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

