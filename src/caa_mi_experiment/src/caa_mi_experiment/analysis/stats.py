"""The statistics of the paper's table: descriptive statistics per controller and the paired
tests of CAA-MI against MI, over trial rows (:mod:`caa_mi_experiment.analysis.rows`).

The conventions (complete trials only, sample SDs, pairing by participant, accuracy in
percent, undefined statistics in words) are those of :mod:`caa_mi_experiment.analysis`.
"""
import math
import warnings
from collections import OrderedDict

import numpy as np
from scipy import stats

from caa_mi_experiment import metric_registry
from caa_mi_experiment.analysis.rows import AI_SWITCH_COLUMNS, BASELINE, CAA_MI, CONDITIONS, MI

#: The paper's table: metric -> its :class:`caa_mi_experiment.metric_registry.Metric` (label,
#: unit, scale from the row's value, decimals), in the table's order.
METRICS = OrderedDict((name, metric_registry.BY_NAME[name]) for name in (
    "completion_time_s", "loa_switches", "ai_switches", "ai_switches_to_teleop_unavailable",
    "operator_switches", "collisions", "path_length_m", "secondary_correct",
    "secondary_accuracy", "time_autonomy_s"))
#: The primary endpoint: what CAA-MI is for, handing the robot to an operator who is looking
#: away, which the rule base rules out but a webcam's availability estimate may not with
#: people. Every other metric of the table is secondary: its p values are Holm-adjusted
#: within each test's family (:func:`holm`), and reported beside the raw ones.
PRIMARY_METRIC = "ai_switches_to_teleop_unavailable"
#: The NASA-TLX scores the table adds with a TLX file, as :data:`METRICS`.
TLX_METRICS = OrderedDict((m.name, m) for m in metric_registry.TLX_METRICS)
#: The AI switches by direction and by situation: described per controller beside the table
#: (not tested: they split a metric the table tests).
AI_SWITCH_BREAKDOWN = OrderedDict((name, metric_registry.BY_NAME[name])
                                  for name in AI_SWITCH_COLUMNS)
#: The metrics the baseline session has (with a TLX file that rates it: the TLX ones too).
BASELINE_METRICS = ("secondary_correct", "secondary_accuracy")

#: The paper's published figures: controller -> metric -> (mean, SD), in the units of
#: :data:`METRICS` (accuracy in percent).
PAPER = {
    MI: {"completion_time_s": (242.0, 21.8), "loa_switches": (6.4, 3.8),
         "ai_switches": (2.0, 1.6), "secondary_correct": (7.6, 3.1),
         "secondary_accuracy": (84.2, 15.6)},
    CAA_MI: {"completion_time_s": (243.5, 24.4), "loa_switches": (5.5, 3.4),
             "ai_switches": (1.75, 1.5), "secondary_correct": (8.5, 3.5),
             "secondary_accuracy": (87.2, 18.9)},
    BASELINE: {"secondary_correct": (8.6, 3.1), "secondary_accuracy": (82.9, 14.2)},
}

#: The paper's participants: its 95% confidence interval of a mean is mean +/- t(0.975,
#: n - 1) SD / sqrt(n) over them (:func:`paper_interval`).
PAPER_PARTICIPANTS = 8
#: A paper figure's role beside a simulated population (:func:`beside_paper`): one the
#: population was fitted to, one it predicts with no refit, or a comparison alone (a
#: population fitted to nothing, or people's trials).
FITTED, PREDICTED, COMPARED = "fitted", "predicted", "compared"

#: Differences are rounded to this many decimals before testing, so that float noise in a
#: subtraction (or a participant mean) is not mistaken for a difference; metrics are
#: themselves rounded to microseconds.
DIFFERENCE_DECIMALS = 9

UNDEFINED_NO_VALUES = "undefined: no values"
UNDEFINED_ONE_VALUE = "undefined: fewer than 2 values"
UNDEFINED_ALL_ZERO = "undefined: all differences are zero"


def undefined_pairs(n):
    """Why a paired statistic of ``n`` pairs (fewer than 2) is undefined, in words."""
    return "undefined: fewer than 2 pairs (%d)" % n


def _undefined_constant(value):
    return ("undefined: every difference is %s, so their SD is zero" % number_text(value))


def number_text(value):
    """A float as short text that still reads back to the same value."""
    text = "%.6g" % value
    return text if float(text) == value else repr(float(value))


def is_complete(row):
    """Whether a trial row counts in the statistics: it ran to its end, and no node fell
    behind its rate (starved)."""
    # Only an explicit false (true) excludes: a hand-written row may leave them empty.
    return row.get("complete") is not False and row.get("starved") is not True


def exclusion_reason(row):
    """Why :func:`is_complete` leaves a row out, in words."""
    if row.get("complete") is False:
        return "incomplete (the trial was interrupted)"
    return "starved (a node fell behind its rate, so the trial does not show the controller)"


def metric_value(row, metric, scale):
    """The row's value of ``metric`` times ``scale`` as a float, or None where it has none."""
    value = row.get(metric)
    if value is None or isinstance(value, bool):
        return None
    return float(value) * scale


def describe(values):
    """n, mean and sample SD (ddof=1) of ``values``, with the reason when one is undefined.

    Returns {"n", "mean", "sd", "undefined"}: mean None without values, sd None with fewer
    than 2; undefined says why in words (None when both are defined).
    """
    n = len(values)
    if n == 0:
        return {"n": 0, "mean": None, "sd": None, "undefined": UNDEFINED_NO_VALUES}
    mean = float(np.mean(values))
    if n < 2:
        return {"n": 1, "mean": mean, "sd": None, "undefined": "SD " + UNDEFINED_ONE_VALUE}
    return {"n": n, "mean": mean, "sd": float(np.std(values, ddof=1)), "undefined": None}


def _scipy_wilcoxon_is_current():
    """Whether stats.wilcoxon takes method="asymptotic" and stats.PermutationMethod()
    (scipy 1.15+). Older ones (1.10 is the newest for Python 3.8) call the first "approx"
    and lack the second; :func:`wilcoxon_fallback` computes the test there."""
    if not hasattr(stats, "PermutationMethod"):
        return False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            stats.wilcoxon([1.0, -2.0, 3.0], method="asymptotic")
    except ValueError:  # "method must be one of ..."
        return False
    return True


#: Whether :func:`wilcoxon_test` calls scipy's wilcoxon for every method it names.
SCIPY_WILCOXON_CURRENT = _scipy_wilcoxon_is_current()


def _wilcoxon_method(differences):
    """The method scipy's "auto" picks for these differences, chosen here so it can be
    named: exact without ties or zeros (n <= 50), an exact permutation test with them for
    n <= 13, else the normal approximation. Returns ("exact", "permutation" or
    "asymptotic", its name in the report)."""
    n = len(differences)
    nonzero = np.abs(differences[differences != 0])
    has_zeros = len(nonzero) < n
    has_ties = len(np.unique(nonzero)) < len(nonzero)
    if n > 50:
        return "asymptotic", "normal approximation"
    if not (has_ties or has_zeros):
        return "exact", "exact"
    if n <= 13:
        return "permutation", "exact permutation: ties or zero differences"
    return "asymptotic", "normal approximation: ties or zero differences"


def wilcoxon_fallback(differences, method):
    """(statistic, p, z) of the two-sided Wilcoxon signed-rank test of ``differences`` as
    scipy 1.15's wilcoxon computes them, for a scipy without its methods (see
    SCIPY_WILCOXON_CURRENT). Zero differences are dropped (zero_method "wilcox").

    method: "exact" (scipy's own, unchanged since 1.10; no ties or zeros), "permutation"
    (every sign flip of the differences, as stats.PermutationMethod() enumerates them for
    n <= 13) or "asymptotic" (the normal approximation, tie-corrected, no continuity
    correction). statistic: the smaller signed-rank sum; z: the normal approximation's Z of
    the positive rank sum, positive when the differences are mostly positive.
    """
    nonzero = differences[differences != 0]
    n = len(nonzero)
    ranks = stats.rankdata(np.abs(nonzero))
    r_plus = float(np.sum(ranks[nonzero > 0]))
    statistic = min(r_plus, float(np.sum(ranks[nonzero < 0])))
    _, ties = np.unique(np.abs(nonzero), return_counts=True)
    variance = n * (n + 1.0) * (2.0 * n + 1.0) - np.sum(ties ** 3 - ties) / 2
    z = (r_plus - n * (n + 1.0) * 0.25) / math.sqrt(variance / 24)
    if method == "exact":
        p = stats.wilcoxon(differences, method="exact").pvalue
    elif method == "asymptotic":
        p = 2 * stats.norm.sf(abs(z))
    else:
        # The positive rank sum of each of the 2^n sign patterns; the p-value as
        # permutation_test takes it: twice the smaller tail, within its tolerance.
        positive = (np.arange(2 ** n)[:, None] >> np.arange(n)) & 1
        null = positive @ ranks
        gamma = abs(np.finfo(float).eps * 100 * r_plus)
        tails = min(np.count_nonzero(null <= r_plus + gamma),
                    np.count_nonzero(null >= r_plus - gamma))
        p = min(1.0, 2 * tails / len(null))
    return statistic, float(p), float(z)


def wilcoxon_test(caa_mi, mi):
    """Wilcoxon signed-rank test of paired samples (CAA-MI minus MI) with scipy.

    Zero differences are dropped (zero_method "wilcox"). Returns {"test", "n_pairs",
    "n_nonzero", "statistic" (scipy's: the smaller of the signed-rank sums), "p", "method",
    "z", "r", "effect_size", "undefined"}. z is the normal approximation's Z without
    continuity correction (positive when CAA-MI is larger) and r = Z / sqrt(N) over the N
    non-zero differences. Undefined (fewer than 2 pairs, or all differences zero): the
    numbers are None and undefined says why.
    """
    differences = np.round(np.asarray(caa_mi, float) - np.asarray(mi, float),
                           DIFFERENCE_DECIMALS)
    n = len(differences)
    nonzero = int(np.count_nonzero(differences))
    result = {"test": "Wilcoxon signed-rank (scipy.stats.wilcoxon, zero differences "
                      "dropped)",
              "n_pairs": n, "n_nonzero": nonzero, "statistic": None, "p": None,
              "method": None, "z": None, "r": None,
              "effect_size": "r = Z/sqrt(N), Z from the normal approximation (no continuity "
                             "correction), N = the non-zero differences",
              "undefined": None}
    if n < 2:
        result["undefined"] = undefined_pairs(n)
        return result
    if nonzero == 0:
        result["undefined"] = UNDEFINED_ALL_ZERO
        return result
    method, method_name = _wilcoxon_method(differences)
    if SCIPY_WILCOXON_CURRENT:
        with warnings.catch_warnings():
            # scipy warns that the normal approximation is poor for small n; the report
            # names the method, so the warning would only be noise on the terminal.
            warnings.simplefilter("ignore")
            test = stats.wilcoxon(differences, method=stats.PermutationMethod()
                                  if method == "permutation" else method)
            # The one-sided form returns the signed Z; its two-sided form is always -|Z|.
            signed = stats.wilcoxon(differences, method="asymptotic", alternative="greater")
        statistic, p, z = float(test.statistic), float(test.pvalue), float(signed.zstatistic)
    else:
        statistic, p, z = wilcoxon_fallback(differences, method)
    result.update(statistic=statistic, p=p, method=method_name, z=z, r=z / math.sqrt(nonzero))
    return result


def paired_t_test(caa_mi, mi):
    """Paired t-test (scipy.stats.ttest_rel) of CAA-MI against MI, with Cohen's d_z.

    Returns {"test", "n_pairs", "t", "df", "p", "mean_difference", "sd_difference", "d_z",
    "undefined"}; d_z = mean difference / SD of the differences. Undefined (fewer than 2
    pairs, all differences zero, or equal differences, whose SD is zero): t, p and d_z are
    None and undefined says why.
    """
    differences = np.round(np.asarray(caa_mi, float) - np.asarray(mi, float),
                           DIFFERENCE_DECIMALS)
    n = len(differences)
    result = {"test": "paired t-test (scipy.stats.ttest_rel)", "n_pairs": n, "t": None,
              "df": None, "p": None, "mean_difference": None, "sd_difference": None,
              "d_z": None, "undefined": None}
    if n < 2:
        result["undefined"] = undefined_pairs(n)
        if n == 1:
            result["mean_difference"] = float(differences[0])
        return result
    mean, sd = float(np.mean(differences)), float(np.std(differences, ddof=1))
    result.update(mean_difference=mean, sd_difference=sd, df=n - 1)
    if not np.any(differences):
        result["undefined"] = UNDEFINED_ALL_ZERO
        return result
    if sd == 0.0:
        result["undefined"] = _undefined_constant(float(differences[0]))
        return result
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # precision warnings: the rounding above handles them
        test = stats.ttest_rel(np.asarray(caa_mi, float), np.asarray(mi, float))
    result.update(t=float(test.statistic), df=int(test.df), p=float(test.pvalue),
                  d_z=mean / sd)
    return result


def holm(p_values):
    """Holm's step-down adjustment of a family of p values (None: undefined, left out of the
    family and returned as None): the i-th smallest of m is multiplied by m - i + 1, each
    at least the one before it, at most 1."""
    defined = sorted((p, i) for i, p in enumerate(p_values) if p is not None)
    adjusted = [None] * len(p_values)
    running = 0.0
    for rank, (p, i) in enumerate(defined):
        running = max(running, min(1.0, (len(defined) - rank) * p))
        adjusted[i] = running
    return adjusted


def _adjust_secondary(metrics):
    """Mark each metric summary primary or secondary, and add the secondary ones' Holm-
    adjusted p ("p_holm") to each test; the primary's p_holm is its raw p."""
    secondary = [e for e in metrics if e["metric"] != PRIMARY_METRIC]
    for e in metrics:
        e["role"] = "primary" if e["metric"] == PRIMARY_METRIC else "secondary"
    for test in ("wilcoxon", "ttest"):
        for e, adjusted in zip(secondary, holm([e[test]["p"] for e in secondary])):
            e[test]["p_holm"] = adjusted
        for e in metrics:
            if e["role"] == "primary":
                e[test]["p_holm"] = e[test]["p"]


def controller_values(rows, metric, scale, controller):
    """The metric's values (times ``scale``) over the rows of ``controller``, where present."""
    return [v for v in (metric_value(r, metric, scale) for r in rows
                        if r.get("controller") == controller) if v is not None]


def _participant_values(rows, metric, scale, controller):
    """{participant: the metric's values over their rows of controller} (values present)."""
    values = {}
    for row in rows:
        if row.get("controller") != controller or not row.get("participant"):
            continue
        value = metric_value(row, metric, scale)
        if value is not None:
            values.setdefault(row["participant"], []).append(value)
    return values


def participant_means(rows, metric, scale, controller):
    """{participant: mean of the metric over their rows of controller} (values present)."""
    return {p: float(np.mean(v))
            for p, v in _participant_values(rows, metric, scale, controller).items()}


def spread(rows, metric, scale, controller):
    """(SD between participants, SD between replicates) of one metric and controller: the
    sample SD of the participants' means, and the pooled SD of each participant's trials
    about their own mean (the simulation's own noise, where a participant ran the
    controller more than once). Each is None where undefined (fewer than 2 participants;
    no participant with 2 trials)."""
    values = _participant_values(rows, metric, scale, controller)
    means = [float(np.mean(v)) for v in values.values()]
    between = float(np.std(means, ddof=1)) if len(means) >= 2 else None
    freedom = sum(len(v) - 1 for v in values.values())
    within = None
    if freedom > 0:
        squares = sum(float(np.sum((np.asarray(v) - np.mean(v)) ** 2)) for v in values.values())
        within = math.sqrt(squares / freedom)
    return between, within


def paired_values(rows, metric, scale):
    """(participants, caa_mi values, mi values, unpaired participants) of one metric: each
    participant's mean per controller, paired over the participants who have both."""
    caa = participant_means(rows, metric, scale, CAA_MI)
    mi = participant_means(rows, metric, scale, MI)
    both = sorted(set(caa) & set(mi))
    unpaired = sorted(set(caa) ^ set(mi))
    return both, [caa[p] for p in both], [mi[p] for p in both], unpaired


def _metric_summary(rows, spec):
    metric, scale = spec.name, spec.scale
    controllers = [MI, CAA_MI]
    if metric in BASELINE_METRICS or controller_values(rows, metric, scale, BASELINE):
        controllers.append(BASELINE)
    by_controller = OrderedDict()
    for controller in controllers:
        by_controller[controller] = describe(controller_values(rows, metric, scale,
                                                               controller))
        between, within = spread(rows, metric, scale, controller)
        by_controller[controller].update(sd_participants=between, sd_replicates=within)
    participants, caa, mi, unpaired = paired_values(rows, metric, scale)
    return OrderedDict([
        ("metric", metric), ("label", spec.label), ("unit", spec.unit),
        ("decimals", spec.decimals),
        ("by_controller", by_controller),
        ("paper", {c: {"mean": PAPER[c][metric][0], "sd": PAPER[c][metric][1]}
                   for c in CONDITIONS if metric in PAPER[c]}),
        ("n_pairs", len(participants)), ("unpaired_participants", unpaired),
        ("wilcoxon", wilcoxon_test(caa, mi)), ("ttest", paired_t_test(caa, mi)),
    ])


def paper_interval(mean, sd, n=PAPER_PARTICIPANTS):
    """The paper's 95% confidence interval (low, high) of a mean it reports with ``sd``."""
    half = stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n)
    return mean - half, mean + half


def beside_paper(metrics, fitted_to=None):
    """Each of the paper's figures beside this run's mean, inside its 95% interval or not.

    metrics: the entries of :func:`summarize`; fitted_to: the conditions the simulated
    population was fitted to (their rows are "fitted", the others "predicted"), or None for
    a population fitted to nothing, or people (every row "compared").
    """
    rows = []
    for entry in metrics:
        for condition, figure in entry["paper"].items():
            low, high = paper_interval(figure["mean"], figure["sd"])
            mean = entry["by_controller"].get(condition, {}).get("mean")
            role = (COMPARED if fitted_to is None
                    else FITTED if condition in fitted_to else PREDICTED)
            rows.append(OrderedDict([
                ("metric", entry["metric"]), ("condition", condition), ("role", role),
                ("paper_mean", figure["mean"]), ("paper_sd", figure["sd"]),
                ("low", low), ("high", high), ("mean", mean),
                ("inside", None if mean is None else bool(low <= mean <= high))]))
    return rows


def summarize(rows, tlx=None, fitted_to=None):
    """The paper's table and tests for a set of trial rows (and NASA-TLX ratings).

    rows: trial rows (:func:`trial_row`, :func:`read_trials_csv`); tlx: rows of
    :func:`read_tlx_csv` or None; fitted_to: the conditions the simulated population was
    fitted to, for :func:`beside_paper` (None: fitted to none). Incomplete trials are
    left out and listed under "excluded"; rows of other controllers (an FLL file) are
    listed under "ignored". For
    each metric of :data:`METRICS` (and :data:`TLX_METRICS` with tlx): n, mean and SD per
    controller (baseline where it has the metric), the paper's figures, and the Wilcoxon
    and paired t-tests of CAA-MI against MI over the participants with both
    (:func:`wilcoxon_test`, :func:`paired_t_test`). JSON-serialisable, without NaN.
    """
    rows = list(rows)
    known = [r for r in rows if r.get("controller") in CONDITIONS]
    ignored = [{"participant": r.get("participant"), "controller": r.get("controller"),
                "bag": r.get("bag")} for r in rows if r.get("controller") not in CONDITIONS]
    excluded = [{"participant": r.get("participant"), "controller": r.get("controller"),
                 "bag": r.get("bag"), "reason": exclusion_reason(r)}
                for r in known if not is_complete(r)]
    included = [r for r in known if is_complete(r)]
    counts = {}
    for r in included:
        key = (r.get("participant") or "", r["controller"])
        counts[key] = counts.get(key, 0) + 1
    metrics = [_metric_summary(included, spec) for spec in METRICS.values()]
    if tlx is not None:
        tlx = list(tlx)
        tlx_rows = [dict(r, tlx_frustration=r["frustration"]) for r in tlx]
        metrics += [_metric_summary(tlx_rows, spec) for spec in TLX_METRICS.values()]
    _adjust_secondary(metrics)
    return OrderedDict([
        ("difference", "CAA-MI minus MI, per participant"),
        ("primary", PRIMARY_METRIC),
        ("n_trials", OrderedDict((c, sum(r["controller"] == c for r in included))
                                 for c in CONDITIONS)),
        ("n_timed_out", sum(bool(r.get("timed_out")) for r in included)),
        ("participants", sorted({r["participant"] for r in included if r.get("participant")})),
        ("without_participant", sum(not r.get("participant") for r in included)),
        ("repeated", [{"participant": p, "controller": c, "trials": n}
                      for (p, c), n in sorted(counts.items()) if n > 1 and p]),
        ("excluded", excluded),
        ("ignored", ignored),
        ("tlx", tlx is not None),
        ("n_tlx", len(tlx) if tlx is not None else 0),
        ("metrics", metrics),
        ("ai_switches_by", [_breakdown_summary(included, spec)
                            for spec in AI_SWITCH_BREAKDOWN.values()]),
        ("fitted_to", None if fitted_to is None else list(fitted_to)),
        ("beside_paper", beside_paper(metrics, fitted_to)),
    ])


def _breakdown_summary(rows, spec):
    """n, mean and SD per controller (MI, CAA-MI) of one metric, untested."""
    by_controller = OrderedDict()
    for controller in (MI, CAA_MI):
        by_controller[controller] = describe(controller_values(rows, spec.name, spec.scale,
                                                               controller))
    return OrderedDict([("metric", spec.name), ("label", spec.label), ("unit", spec.unit),
                        ("decimals", spec.decimals), ("by_controller", by_controller)])

