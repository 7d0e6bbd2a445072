"""Trial rows: trials.csv, the NASA-TLX and --info files, and the order of a participant's trials.

A trial row is a plain dict with :data:`TRIAL_COLUMNS`, made from
:func:`caa_mi_experiment.metrics.compute_metrics` by :func:`trial_row` or read back from
trials.csv by :func:`read_trials_csv`; the conventions of the rows are those of
:mod:`caa_mi_experiment.analysis`.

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
from collections import OrderedDict

from caa_mi.csv_io import check_participant_id, escaped, finite_number, read_csv
from caa_mi_experiment import tlx
from caa_mi_experiment.metric_registry import BY_NAME
from caa_mi_experiment.trial import BASELINE, CAA_MI, CONDITIONS, MI

#: The columns of the AI switches' breakdown, by direction and by situation.
AI_SWITCH_COLUMNS = ("ai_switches_to_teleop", "ai_switches_to_autonomy",
                     "ai_switches_in_noise", "ai_switches_operator_away",
                     "ai_switches_operator_driving", "ai_switches_hands_off")

#: The protocol a trial ran under (its schedule's parameters).
PROTOCOL_COLUMNS = ("protocol_overlap", "protocol_noise_windows", "protocol_noise_period",
                    "protocol_secondary_duration", "protocol_max_rotation")

#: The columns of trials.csv, in order.
TRIAL_COLUMNS = (
    "participant", "controller", "order", "seed") + PROTOCOL_COLUMNS + (
    "completion_time_s", "timed_out",
    "waypoints_visited", "loa_switches", "operator_switches", "ai_switches",
    "ai_switches_to_teleop_unavailable") + AI_SWITCH_COLUMNS + (
    "time_teleop_s", "time_autonomy_s", "collisions", "path_length_m", "secondary_answers",
    "secondary_correct", "secondary_accuracy", "complete", "starved", "bag")

#: The columns a trials.csv written before they existed lacks: read as unknown.
LATER_COLUMNS = AI_SWITCH_COLUMNS + ("starved",) + PROTOCOL_COLUMNS

#: Each column's type: a metric's from the registry; order and bag are trials.csv's own.
COLUMN_TYPES = dict({c: BY_NAME[c].type for c in TRIAL_COLUMNS if c not in ("order", "bag")},
                    order=int, bag=str)

CONTROLLER_LABELS = {MI: "MI", CAA_MI: "CAA-MI", BASELINE: "baseline"}

#: The columns a baseline (secondary-task-only) row keeps; the others are empty.
BASELINE_COLUMNS = ("participant", "controller", "order", "seed",
                    "protocol_secondary_duration", "protocol_max_rotation", "secondary_answers",
                    "secondary_correct", "secondary_accuracy", "complete", "starved", "bag")

TLX_SUBSCALES = tuple(tlx.SCALES)
TLX_COLUMNS = ("participant", "controller") + TLX_SUBSCALES

#: Info stamps at or after this (s since the epoch, September 2001) are wall-clock times.
#: Sim time restarts near 0 in every simulated trial, so its stamps say nothing about which
#: trial ran first; only wall-clock stamps order a participant's trials.
WALL_CLOCK_MIN_S = 1e9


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
    return None if value is None else COLUMN_TYPES[column](value)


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


def _parse_trial_cell(column, text):
    if text == "":
        return None
    kind = COLUMN_TYPES[column]
    if kind is str:
        return text
    if kind is bool:
        lowered = text.lower()
        if lowered in ("true", "1"):
            return True
        if lowered in ("false", "0"):
            return False
        raise ValueError("%r is not true or false" % text)
    if kind is int:
        try:
            return int(text)
        except ValueError:
            raise ValueError("%r is not an integer" % text) from None
    try:
        return finite_number(text)
    except ValueError:
        raise ValueError("%r is not a (finite) number" % text) from None


def read_trials_csv(path):
    """Read a trials.csv written by :func:`write_trials_csv` (or by hand) into rows.

    Cells are typed as the rows :func:`trial_row` makes (empty cells None). Raises one
    ValueError naming the file, the line and the column of the first malformed cell, a
    missing column, or a line with the wrong number of fields.
    """
    rows = []
    required = [c for c in TRIAL_COLUMNS if c not in LATER_COLUMNS]
    for line, cells in read_csv(path, required, "trials CSV"):
        row = OrderedDict()
        for column in TRIAL_COLUMNS:
            try:
                row[column] = _parse_trial_cell(column, cells.get(column, ""))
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
        if controller not in CONDITIONS:
            raise ValueError("%s, column 'controller': unknown controller %r (expected one "
                             "of %s)" % (where, cells["controller"], ", ".join(CONDITIONS)))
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
                value = finite_number(text)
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

