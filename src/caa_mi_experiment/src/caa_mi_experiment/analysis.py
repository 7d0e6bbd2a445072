"""The analysis of a set of trials: the paper's table, its statistics, and parameter sweeps.

Pure (no rospy, no rosbag): it works on trial rows, plain dicts with :data:`TRIAL_COLUMNS`
made from :func:`caa_mi_experiment.metrics.compute_metrics` by :func:`trial_row`, so simulated and
human trials are analysed by the same code. ``analyze`` (:mod:`caa_mi_experiment.analyze_cli`)
turns bags into rows and writes what this module computes.

Conventions:

* Controllers are ``mi``, ``caa_mi`` and ``baseline``. A baseline row is a
  secondary-task-only session: only its secondary_* columns (and participant, order, seed,
  complete, bag) are meaningful, the others are empty.
* Incomplete trials (``complete`` false: the run was interrupted) are left out of every
  statistic and listed in the summary; a timed-out trial ran to its end and counts.
* Means and SDs are over trials; the SD is the sample SD (ddof=1). The paired tests compare
  CAA-MI with MI over the participants who have both (a participant with several trials of
  one controller contributes their mean). Differences are CAA-MI minus MI.
* Secondary-task accuracy is reported in percent, as the paper reports it (the rows hold
  the fraction correct / answers).
* A statistic that is undefined (no values, fewer than 2, all differences zero, zero
  variance) is None with the reason in words beside it, never NaN.

NASA-TLX file (:func:`read_tlx_csv`): a CSV file with a header line naming at least the
columns ``participant, controller, mental, physical, temporal, performance, effort,
frustration`` (any order; other columns, e.g. notes, are ignored), then one line per
participant and controller (``mi``, ``caa_mi`` or ``baseline``; ``MI`` and ``CAA-MI`` are
accepted too). Each of the six subscales is the raw rating 0-100 (the paper's raw TLX, no
pairwise weighting); the raw TLX score is their mean. Blank lines are skipped. Example::

    participant,controller,mental,physical,temporal,performance,effort,frustration
    P01,mi,55,10,40,30,50,35
    P01,caa_mi,45,10,35,25,45,20
"""
import csv
import math
import os
import warnings
from collections import OrderedDict

import numpy as np
from scipy import stats

from caa_mi.csv_io import check_participant_id, escaped, read_csv
from caa_mi_experiment import tlx

#: The columns of trials.csv, in order.
TRIAL_COLUMNS = (
    "participant", "controller", "order", "seed", "completion_time_s", "timed_out",
    "waypoints_visited", "loa_switches", "operator_switches", "ai_switches",
    "ai_switches_to_teleop_unavailable", "time_teleop_s", "time_autonomy_s", "collisions",
    "path_length_m", "secondary_answers", "secondary_correct", "secondary_accuracy",
    "complete", "bag",
)

_STR_COLUMNS = ("participant", "controller", "bag")
_BOOL_COLUMNS = ("timed_out", "complete")
_INT_COLUMNS = ("order", "seed", "waypoints_visited", "loa_switches", "operator_switches",
                "ai_switches", "ai_switches_to_teleop_unavailable", "collisions",
                "secondary_answers", "secondary_correct")
_FLOAT_COLUMNS = ("completion_time_s", "time_teleop_s", "time_autonomy_s", "path_length_m",
                  "secondary_accuracy")

MI, CAA_MI, BASELINE = "mi", "caa_mi", "baseline"
CONTROLLERS = (MI, CAA_MI, BASELINE)
CONTROLLER_LABELS = {MI: "MI", CAA_MI: "CAA-MI", BASELINE: "baseline"}

#: The columns a baseline (secondary-task-only) row keeps; the others are empty.
BASELINE_COLUMNS = ("participant", "controller", "order", "seed", "secondary_answers",
                    "secondary_correct", "secondary_accuracy", "complete", "bag")

#: metric -> (label, unit, scale from the row's value, decimals in the table). Order is
#: the table's.
METRICS = OrderedDict([
    ("completion_time_s", ("Completion time", "s", 1.0, 1)),
    ("loa_switches", ("LOA switches", "", 1.0, 2)),
    ("ai_switches", ("AI switches", "", 1.0, 2)),
    ("ai_switches_to_teleop_unavailable", ("AI switches to teleop while unavailable", "",
                                           1.0, 2)),
    ("operator_switches", ("Operator switches", "", 1.0, 2)),
    ("collisions", ("Collisions", "", 1.0, 2)),
    ("path_length_m", ("Path length", "m", 1.0, 1)),
    ("secondary_correct", ("Secondary task: correct answers", "", 1.0, 2)),
    ("secondary_accuracy", ("Secondary task: accuracy", "%", 100.0, 1)),
    ("time_autonomy_s", ("Time in autonomy", "s", 1.0, 1)),
])
TLX_METRICS = OrderedDict([
    ("tlx_raw", ("NASA-TLX (raw)", "", 1.0, 1)),
    ("tlx_frustration", ("NASA-TLX frustration", "", 1.0, 1)),
])
#: The metrics the baseline session has (with a TLX file that rates it: the TLX ones too).
BASELINE_METRICS = ("secondary_correct", "secondary_accuracy")

TLX_SUBSCALES = tuple(tlx.SCALES)
TLX_COLUMNS = ("participant", "controller") + TLX_SUBSCALES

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

#: Differences are rounded to this many decimals before testing, so that float noise in a
#: subtraction (or a participant mean) is not mistaken for a difference; metrics are
#: themselves rounded to microseconds.
DIFFERENCE_DECIMALS = 9

#: Info stamps at or after this (s since the epoch, September 2001) are wall-clock times.
#: Sim time restarts near 0 in every simulated trial, so its stamps say nothing about which
#: trial ran first; only wall-clock stamps order a participant's trials.
WALL_CLOCK_MIN_S = 1e9

UNDEFINED_NO_VALUES = "undefined: no values"
UNDEFINED_ONE_VALUE = "undefined: fewer than 2 values"
UNDEFINED_ALL_ZERO = "undefined: all differences are zero"


def _undefined_pairs(n):
    return "undefined: fewer than 2 pairs (%d)" % n


def _undefined_constant(value):
    return ("undefined: every difference is %s, so their SD is zero" % _number(value))


def _number(value):
    """A float as short text that still reads back to the same value."""
    text = "%.6g" % value
    return text if float(text) == value else repr(float(value))


# --------------------------------------------------------------------------- trial rows

def trial_row(metrics, order=None, bag=""):
    """One row of trials.csv (a dict with :data:`TRIAL_COLUMNS`) from a trial's metrics.

    metrics: :func:`caa_mi_experiment.metrics.compute_metrics`' dict (participant and controller
    may have been replaced by the caller). order: the trial's position among the
    participant's trials (1, 2, ...) or None when unknown. bag: the bag's path. A baseline
    row (controller "baseline") keeps only :data:`BASELINE_COLUMNS`; the rest are None.
    """
    if order is not None and (isinstance(order, bool) or not isinstance(order, int)
                              or order < 1):
        raise ValueError("order must be a positive integer or None, not %r" % (order,))
    row = OrderedDict()
    for column in TRIAL_COLUMNS:
        if column == "order":
            row[column] = order
        elif column == "bag":
            row[column] = str(bag)
        else:
            row[column] = _typed(column, metrics.get(column))
    if row["controller"] == BASELINE:
        for column in TRIAL_COLUMNS:
            if column not in BASELINE_COLUMNS:
                row[column] = None
    return row


def _typed(column, value):
    """The value as its column's type, so a row reads back from trials.csv unchanged."""
    if value is None:
        return None
    if column in _FLOAT_COLUMNS:
        return float(value)
    if column in _INT_COLUMNS:
        return int(value)
    if column in _BOOL_COLUMNS:
        return bool(value)
    return str(value)


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError("a trial row holds %r, which trials.csv cannot store" % value)
        return repr(value)
    return str(value)


def write_trials_csv(rows, path):
    """Write trial rows (dicts with :data:`TRIAL_COLUMNS`) to the CSV file ``path``.

    Empty cells are None; booleans are ``true``/``false``; floats keep every digit, so
    :func:`read_trials_csv` gives the same rows back.
    """
    lines = [[_cell(row.get(column)) for column in TRIAL_COLUMNS] for row in rows]
    with open(path, "w", encoding="utf-8", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(TRIAL_COLUMNS)
        writer.writerows(escaped(line) for line in lines)


def _parse_float(text):
    value = float(text)
    if not math.isfinite(value):
        raise ValueError("not a finite number")
    return value


def _parse_trial_cell(column, text):
    if text == "":
        return None
    if column in _STR_COLUMNS:
        return text
    if column in _BOOL_COLUMNS:
        lowered = text.lower()
        if lowered in ("true", "1"):
            return True
        if lowered in ("false", "0"):
            return False
        raise ValueError("%r is not true or false" % text)
    if column in _INT_COLUMNS:
        try:
            return int(text)
        except ValueError:
            raise ValueError("%r is not an integer" % text) from None
    try:
        return _parse_float(text)
    except ValueError:
        raise ValueError("%r is not a (finite) number" % text) from None


def read_trials_csv(path):
    """Read a trials.csv written by :func:`write_trials_csv` (or by hand) into rows.

    Cells are typed as the rows :func:`trial_row` makes (empty cells None). Raises one
    ValueError naming the file, the line and the column of the first malformed cell, a
    missing column, or a line with the wrong number of fields.
    """
    rows = []
    for line, cells in read_csv(path, TRIAL_COLUMNS, "trials CSV"):
        row = OrderedDict()
        for column in TRIAL_COLUMNS:
            try:
                row[column] = _parse_trial_cell(column, cells[column])
            except ValueError as error:
                raise ValueError("%s: line %d, column %r: %s"
                                 % (path, line, column, error)) from None
        if row["order"] is not None and row["order"] < 1:
            raise ValueError("%s: line %d, column 'order': %d is not a positive integer"
                             % (path, line, row["order"]))
        rows.append(row)
    return rows


def normalize_controller(name):
    """``mi``, ``caa_mi`` or ``baseline`` from how a person may write it (MI, CAA-MI)."""
    return name.strip().lower().replace("-", "_")


def read_tlx_csv(path):
    """Read a NASA-TLX file (format in the module docstring) into a list of dicts.

    Each dict has participant, controller (normalised: mi, caa_mi, baseline), the six
    subscales as floats, tlx_raw (their mean) and line (the file's line). A missing column
    or value, a value that is not a number or is outside 0-100, an unknown controller, or a
    second line for the same participant and controller raises one ValueError naming the
    file, the line and what is wrong.
    """
    rows, seen = [], {}
    for line, cells in read_csv(path, TLX_COLUMNS, "NASA-TLX file"):
        where = "%s: line %d" % (path, line)
        participant = cells["participant"]
        if not participant:
            raise ValueError("%s, column 'participant': missing" % where)
        try:
            check_participant_id(participant)
        except ValueError as error:
            raise ValueError("%s, column 'participant': %s" % (where, error)) from None
        controller = normalize_controller(cells["controller"])
        if controller not in CONTROLLERS:
            raise ValueError("%s, column 'controller': unknown controller %r (expected one "
                             "of %s)" % (where, cells["controller"], ", ".join(CONTROLLERS)))
        key = (participant, controller)
        if key in seen:
            raise ValueError("%s: a second rating of participant %s with %s (the first is "
                             "on line %d)" % (where, participant, controller, seen[key]))
        seen[key] = line
        row = {"participant": participant, "controller": controller, "line": line}
        for scale in TLX_SUBSCALES:
            text = cells[scale]
            if text == "":
                raise ValueError("%s, column %r: missing" % (where, scale))
            try:
                value = _parse_float(text)
            except ValueError:
                raise ValueError("%s, column %r: %r is not a number" % (where, scale, text)) \
                    from None
            if not 0.0 <= value <= 100.0:
                raise ValueError("%s, column %r: %s is outside 0-100" % (where, scale, text))
            row[scale] = value
        row["tlx_raw"] = sum(row[s] for s in TLX_SUBSCALES) / len(TLX_SUBSCALES)
        rows.append(row)
    return rows


def read_info_csv(path):
    """Read an --info CSV: columns bag, participant, controller and optionally order.

    Returns a list of dicts with bag (as written), participant, controller (normalised),
    order (int or None) and line. An empty participant or controller, an order that is not
    a positive integer, or a bag named twice raises one ValueError naming the line.
    """
    rows, seen = [], {}
    for line, cells in read_csv(path, ("bag", "participant", "controller"), "info CSV"):
        where = "%s: line %d" % (path, line)
        for column in ("bag", "participant", "controller"):
            if not cells[column]:
                raise ValueError("%s, column %r: missing" % (where, column))
        try:
            check_participant_id(cells["participant"])
        except ValueError as error:
            raise ValueError("%s, column 'participant': %s" % (where, error)) from None
        if cells["bag"] in seen:
            raise ValueError("%s, column 'bag': %s is already on line %d"
                             % (where, cells["bag"], seen[cells["bag"]]))
        seen[cells["bag"]] = line
        order = None
        text = cells.get("order", "")
        if text:
            try:
                order = int(text)
            except ValueError:
                order = 0
            if order < 1:
                raise ValueError("%s, column 'order': %r is not a positive integer"
                                 % (where, text))
        rows.append({"bag": cells["bag"], "participant": cells["participant"],
                     "controller": normalize_controller(cells["controller"]),
                     "order": order, "line": line})
    return rows


def order_by_start(trials):
    """Each trial's order among its participant's MI and CAA-MI trials, from when it started.

    trials: (key, participant, controller, info_time) tuples; returns {key: order or None}.
    A participant's trials are ordered only when every one of them has a wall-clock stamp
    (at or after :data:`WALL_CLOCK_MIN_S`) and no two stamps are equal; otherwise (sim time,
    which restarts with every simulated trial) their order is None. Baseline sessions get
    None: the order is that of the two conditions.
    """
    orders = {key: None for key, _, _, _ in trials}
    by_participant = {}
    for key, participant, controller, stamp in trials:
        if controller != BASELINE:
            by_participant.setdefault(participant, []).append((stamp, key))
    for participant, stamped in by_participant.items():
        stamps = [s for s, _ in stamped]
        if not participant or any(s is None or s < WALL_CLOCK_MIN_S for s in stamps):
            continue
        if len(set(stamps)) != len(stamps):
            continue
        for position, (_, key) in enumerate(sorted(stamped), start=1):
            orders[key] = position
    return orders


# --------------------------------------------------------------------------- statistics

def _is_complete(row):
    # Only an explicit false excludes: a hand-written baseline row may leave it empty.
    return row.get("complete") is not False


def _value(row, metric, scale):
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
        result["undefined"] = _undefined_pairs(n)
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
        result["undefined"] = _undefined_pairs(n)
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


def _per_participant(rows, metric, scale, controller):
    """{participant: mean of the metric over their rows of controller} (values present)."""
    sums = {}
    for row in rows:
        if row.get("controller") != controller or not row.get("participant"):
            continue
        value = _value(row, metric, scale)
        if value is not None:
            sums.setdefault(row["participant"], []).append(value)
    return {p: float(np.mean(v)) for p, v in sums.items()}


def _pairs(rows, metric, scale):
    """(participants, caa_mi values, mi values, unpaired participants) of one metric."""
    caa = _per_participant(rows, metric, scale, CAA_MI)
    mi = _per_participant(rows, metric, scale, MI)
    both = sorted(set(caa) & set(mi))
    unpaired = sorted(set(caa) ^ set(mi))
    return both, [caa[p] for p in both], [mi[p] for p in both], unpaired


def _metric_summary(rows, metric, spec):
    label, unit, scale, decimals = spec
    controllers = [MI, CAA_MI]
    baseline_values = [v for v in (_value(r, metric, scale) for r in rows
                                   if r.get("controller") == BASELINE) if v is not None]
    if metric in BASELINE_METRICS or baseline_values:
        controllers.append(BASELINE)
    by_controller = OrderedDict()
    for controller in controllers:
        values = [v for v in (_value(r, metric, scale) for r in rows
                              if r.get("controller") == controller) if v is not None]
        by_controller[controller] = describe(values)
    participants, caa, mi, unpaired = _pairs(rows, metric, scale)
    return OrderedDict([
        ("metric", metric), ("label", label), ("unit", unit), ("decimals", decimals),
        ("by_controller", by_controller),
        ("paper", {c: {"mean": PAPER[c][metric][0], "sd": PAPER[c][metric][1]}
                   for c in CONTROLLERS if metric in PAPER[c]}),
        ("n_pairs", len(participants)), ("unpaired_participants", unpaired),
        ("wilcoxon", wilcoxon_test(caa, mi)), ("ttest", paired_t_test(caa, mi)),
    ])


def summarize(rows, tlx=None):
    """The paper's table and tests for a set of trial rows (and NASA-TLX ratings).

    rows: trial rows (:func:`trial_row`, :func:`read_trials_csv`); tlx: rows of
    :func:`read_tlx_csv` or None. Incomplete trials are left out and listed under
    "excluded"; rows of other controllers (an FLL file) are listed under "ignored". For
    each metric of :data:`METRICS` (and :data:`TLX_METRICS` with tlx): n, mean and SD per
    controller (baseline where it has the metric), the paper's figures, and the Wilcoxon
    and paired t-tests of CAA-MI against MI over the participants with both
    (:func:`wilcoxon_test`, :func:`paired_t_test`). JSON-serialisable, without NaN.
    """
    rows = list(rows)
    known = [r for r in rows if r.get("controller") in CONTROLLERS]
    ignored = [{"participant": r.get("participant"), "controller": r.get("controller"),
                "bag": r.get("bag")} for r in rows if r.get("controller") not in CONTROLLERS]
    excluded = [{"participant": r.get("participant"), "controller": r.get("controller"),
                 "bag": r.get("bag"), "reason": "incomplete (the trial was interrupted)"}
                for r in known if not _is_complete(r)]
    included = [r for r in known if _is_complete(r)]
    counts = {}
    for r in included:
        key = (r.get("participant") or "", r["controller"])
        counts[key] = counts.get(key, 0) + 1
    metrics = [_metric_summary(included, m, spec) for m, spec in METRICS.items()]
    if tlx is not None:
        tlx = list(tlx)
        tlx_rows = [dict(r, tlx_frustration=r["frustration"]) for r in tlx]
        metrics += [_metric_summary(tlx_rows, m, spec) for m, spec in TLX_METRICS.items()]
    return OrderedDict([
        ("difference", "CAA-MI minus MI, per participant"),
        ("n_trials", OrderedDict((c, sum(r["controller"] == c for r in included))
                                 for c in CONTROLLERS)),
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
    ])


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
    import json

    _check_finite(summary)
    return json.dumps(summary, indent=2, allow_nan=False)


# --------------------------------------------------------------------------- markdown

def _fmt(value, decimals):
    return "%.*f" % (decimals, value)


def _mean_sd(stat, decimals, percent):
    if stat is None or stat["mean"] is None:
        return "—"
    unit = "%" if percent else ""
    mean = _fmt(stat["mean"], decimals) + unit
    sd = "SD undefined" if stat["sd"] is None else _fmt(stat["sd"], decimals) + unit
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


def _metric_title(entry):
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
        cells = [_metric_title(entry)]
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
                   "differences)" % (_number(w["statistic"]), _p(w["p"]), w["method"],
                                     w["z"], w["r"], w["n_nonzero"]))
        if t["undefined"]:
            tt = "t-test " + t["undefined"]
        else:
            tt = ("t(%d) = %.2f, p = %s, mean difference %.3g (SD %.3g), d_z = %.2f"
                  % (t["df"], t["t"], _p(t["p"]), t["mean_difference"], t["sd_difference"],
                     t["d_z"]))
        lines.append("- %s: %s; %s; %s." % (_metric_title(entry), "; ".join(parts), wil, tt))
    lines += ["", "Wilcoxon: scipy.stats.wilcoxon, zero differences dropped; r = Z/sqrt(N) "
              "with Z from the normal approximation. t-test: scipy.stats.ttest_rel; "
              "d_z = mean difference / SD of the differences. SDs are sample SDs (ddof=1)."]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- plots

def _figure(width, height):
    # The object API on an Agg canvas: no pyplot, no display, the caller's backend untouched.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def box_plots(rows, out_dir, tlx=None):
    """Write one PNG per metric, ``out_dir/box_<metric>.png``, a box per controller.

    Uses the complete trials of rows (as :func:`summarize`), and with tlx the TLX
    metrics. Each box shows its trials as points; the paper's mean and SD, where the paper
    gives them, are drawn beside it. Returns the paths written.
    """
    included = [r for r in rows if r.get("controller") in CONTROLLERS and _is_complete(r)]
    sources = [(m, spec, included) for m, spec in METRICS.items()]
    if tlx is not None:
        tlx_rows = [dict(r, tlx_frustration=r["frustration"]) for r in tlx]
        sources += [(m, spec, tlx_rows) for m, spec in TLX_METRICS.items()]
    paths = []
    for metric, (label, unit, scale, _), source in sources:
        data = []
        for controller in CONTROLLERS:
            values = [v for v in (_value(r, metric, scale) for r in source
                                  if r.get("controller") == controller) if v is not None]
            if values or (controller != BASELINE) or metric in BASELINE_METRICS:
                data.append((controller, values))
        fig = _figure(6, 4.5)
        ax = fig.subplots()
        positions = list(range(1, len(data) + 1))
        filled = [(p, v) for p, (_, v) in zip(positions, data) if v]
        if filled:
            ax.boxplot([v for _, v in filled], positions=[p for p, _ in filled], widths=0.5,
                       showmeans=True, manage_ticks=False)
            # Deterministic jitter, so the same data always gives the same picture.
            rng = np.random.default_rng(0)
            for p, values in filled:
                ax.scatter(p + rng.uniform(-0.12, 0.12, len(values)), values, s=14,
                           color="tab:blue", alpha=0.6, zorder=3)
        else:
            ax.text(0.5, 0.5, "no values", transform=ax.transAxes, ha="center",
                    va="center", color="gray")
        shown_paper = False
        for p, (controller, _) in zip(positions, data):
            if metric in PAPER[controller]:
                mean, sd = PAPER[controller][metric]
                ax.errorbar(p + 0.35, mean, yerr=sd, fmt="D", color="tab:red", capsize=4,
                            label=None if shown_paper else "paper mean (SD)")
                shown_paper = True
        for p, (_, values) in zip(positions, data):
            ax.annotate("n=%d" % len(values), (p, 0), xycoords=("data", "axes fraction"),
                        xytext=(0, 3), textcoords="offset points", ha="center", fontsize=8,
                        color="gray")
        ax.set_xticks(positions)
        ax.set_xticklabels([CONTROLLER_LABELS[c] for c, _ in data])
        ax.set_xlim(0.4, len(data) + 0.8)
        ax.set_ylabel(label + (" (%s)" % unit if unit else ""))
        ax.set_title(label)
        ax.grid(True, axis="y", alpha=0.3)
        if shown_paper:
            ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        path = os.path.join(out_dir, "box_%s.png" % metric)
        fig.savefig(path, format="png")
        paths.append(path)
    return paths


# --------------------------------------------------------------------------- sweeps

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
        result["undefined"] = _undefined_pairs(n)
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
        _, _, scale, _ = METRICS[metric]
        points = []
        for value in values:
            included = [r for r in results[value] if _is_complete(r)]
            _, caa, mi, unpaired = _pairs(included, metric, scale)
            point = {"value": value}
            point.update(mean_ci([a - b for a, b in zip(caa, mi)], confidence))
            point["unpaired"] = len(unpaired)
            points.append(point)
        label, unit, _, decimals = METRICS[metric]
        entries.append(OrderedDict([("metric", metric), ("label", label), ("unit", unit),
                                    ("decimals", decimals), ("points", points)]))
    return OrderedDict([
        ("difference", "CAA-MI minus MI, per participant"),
        ("confidence", confidence),
        ("values", values),
        ("excluded", [{"value": v, "incomplete": sum(not _is_complete(r) for r in results[v])}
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
                    else _fmt(point["mean_difference"], decimals))
            ci = (point["undefined"] if point["undefined"] else "[%s, %s]" % (
                _fmt(point["ci_low"], decimals), _fmt(point["ci_high"], decimals)))
            lines.append("| %s | %s | %d | %s | %s |" % (_metric_title(entry), point["value"],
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
    fig = _figure(4.2 * columns, 3.2 * rows)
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
