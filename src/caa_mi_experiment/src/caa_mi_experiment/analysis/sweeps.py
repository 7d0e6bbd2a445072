"""Parameter sweeps: the CAA-MI minus MI difference of each metric at each value of a varied
parameter, with its confidence interval, as a table and a plot."""
import math
from collections import OrderedDict

import numpy as np
from scipy import stats

from caa_mi_experiment.analysis.plots import agg_figure
from caa_mi_experiment.analysis.report import decimal_text, metric_title
from caa_mi_experiment.analysis.stats import (DIFFERENCE_DECIMALS, METRICS, is_complete,
                                              paired_values, undefined_pairs)


def mean_ci(differences, confidence=0.95):
    """Mean of paired differences with a t-distribution confidence interval.

    Returns {"n_pairs", "mean_difference", "sd_difference", "ci_low", "ci_high",
    "undefined"}: the interval is mean ± t(1 - (1 - confidence)/2, n - 1) SD / sqrt(n);
    with fewer than 2 pairs it is undefined (None, the reason in words).
    """
    d = np.round(np.asarray(differences, float), DIFFERENCE_DECIMALS)
    n = len(d)
    result = {"n_pairs": n, "mean_difference": float(np.mean(d)) if n else None,
              "sd_difference": None, "ci_low": None, "ci_high": None, "undefined": None}
    if n < 2:
        result["undefined"] = undefined_pairs(n)
        return result
    sd = float(np.std(d, ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    result.update(sd_difference=sd, ci_low=result["mean_difference"] - half,
                  ci_high=result["mean_difference"] + half)
    return result


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def sweep_summary(results, metrics=None, confidence=0.95):
    """The CAA-MI minus MI difference of each metric at each value of a varied parameter.

    results: {value: trial rows} (e.g. the laser noise level -> the trials run with it);
    metrics: keys of :data:`METRICS` (all of them by default). Incomplete trials are left
    out (counted per value). Per metric and value: the mean paired difference over the
    participants with both controllers and its confidence interval (:func:`mean_ci`).
    Values are sorted when they are all numbers, else kept in the given order.
    """
    metrics = list(METRICS) if metrics is None else list(metrics)
    unknown = [m for m in metrics if m not in METRICS]
    if unknown:
        raise ValueError("unknown metric %r (known: %s)" % (unknown[0], ", ".join(METRICS)))
    values = list(results)
    if values and all(_is_number(v) for v in values):
        values = sorted(values)
    entries = []
    for metric in metrics:
        spec = METRICS[metric]
        points = []
        for value in values:
            included = [r for r in results[value] if is_complete(r)]
            _, caa, mi, unpaired = paired_values(included, metric, spec.scale)
            point = {"value": value}
            point.update(mean_ci([a - b for a, b in zip(caa, mi)], confidence))
            point["unpaired"] = len(unpaired)
            points.append(point)
        entries.append(OrderedDict([("metric", metric), ("label", spec.label),
                                    ("unit", spec.unit), ("decimals", spec.decimals),
                                    ("points", points)]))
    return OrderedDict([
        ("difference", "CAA-MI minus MI, per participant"),
        ("confidence", confidence),
        ("values", values),
        ("excluded", [{"value": v, "incomplete": sum(not is_complete(r) for r in results[v])}
                      for v in values]),
        ("metrics", entries),
    ])


def sweep_markdown(sweep, varied="value"):
    """The sweep as a Markdown table: metric, value, pairs, mean difference, CI."""
    level = int(round(sweep["confidence"] * 100))
    lines = ["| metric | %s | pairs | CAA-MI − MI mean | %d%% CI |" % (varied, level),
             "|---|---|---|---|---|"]
    for entry in sweep["metrics"]:
        decimals = entry["decimals"] + 1
        for point in entry["points"]:
            mean = ("—" if point["mean_difference"] is None
                    else decimal_text(point["mean_difference"], decimals))
            ci = (point["undefined"] if point["undefined"] else "[%s, %s]" % (
                decimal_text(point["ci_low"], decimals), decimal_text(point["ci_high"], decimals)))
            lines.append("| %s | %s | %d | %s | %s |" % (metric_title(entry), point["value"],
                                                        point["n_pairs"], mean, ci))
    return "\n".join(lines) + "\n"


def sweep_plot(sweep, path, varied="value"):
    """Plot a :func:`sweep_summary` to the PNG ``path``: one panel per metric, the mean
    difference with its CI as error bars against the varied value (a point without a CI
    is drawn hollow; a value without pairs is left out)."""
    entries = sweep["metrics"]
    numeric = all(_is_number(v) for v in sweep["values"])
    columns = min(3, max(1, len(entries)))
    rows = max(1, math.ceil(len(entries) / columns))
    fig = agg_figure(4.2 * columns, 3.2 * rows)
    axes = np.atleast_1d(fig.subplots(rows, columns, squeeze=False)).ravel()
    for ax, entry in zip(axes, entries):
        xs = [(v if numeric else i) for i, v in enumerate(sweep["values"])]
        with_ci = [(x, p) for x, p in zip(xs, entry["points"]) if p["ci_low"] is not None]
        without = [(x, p) for x, p in zip(xs, entry["points"])
                   if p["ci_low"] is None and p["mean_difference"] is not None]
        if with_ci:
            means = [p["mean_difference"] for _, p in with_ci]
            ax.errorbar([x for x, _ in with_ci], means,
                        yerr=[[p["mean_difference"] - p["ci_low"] for _, p in with_ci],
                              [p["ci_high"] - p["mean_difference"] for _, p in with_ci]],
                        fmt="o-", color="tab:blue", capsize=4)
        if without:
            ax.scatter([x for x, _ in without], [p["mean_difference"] for _, p in without],
                       facecolors="none", edgecolors="tab:blue")
        if not with_ci and not without:
            ax.text(0.5, 0.5, "no pairs", transform=ax.transAxes, ha="center", va="center",
                    color="gray")
        ax.axhline(0.0, color="gray", lw=0.8, ls="--")
        if not numeric:
            ax.set_xticks(xs)
            ax.set_xticklabels([str(v) for v in sweep["values"]])
        ax.set_title(entry["label"], fontsize=10)
        ax.set_xlabel(varied)
        ax.set_ylabel("CAA-MI − MI" + (" (%s)" % entry["unit"] if entry["unit"] else ""))
        ax.grid(True, alpha=0.3)
    for ax in axes[len(entries):]:
        ax.set_visible(False)
    fig.suptitle("CAA-MI minus MI with %d%% CI" % int(round(sweep["confidence"] * 100)))
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, format="png")
