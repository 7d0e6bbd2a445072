"""The one registry of the metrics: each one's name, label, unit, type and decimals.

What names a metric elsewhere is derived from it: metrics.json's keys and their order
(:data:`caa_mi_experiment.metrics.METRIC_KEYS`), the types of trials.csv's columns
(:mod:`caa_mi_experiment.analysis.rows`), the labels, units, scales and decimals of the
paper's table, its plots and sweeps (:data:`caa_mi_experiment.analysis.stats.METRICS` and
``TLX_METRICS``), and how run_trial's summary shows one trial's value (:meth:`Metric.show`).
Which metrics a table shows, in which order, is the table's own choice.
"""
from collections import OrderedDict
from typing import NamedTuple, Optional


class Metric(NamedTuple):
    """One metric.

    name: its key in metrics.json, trials.csv and summary.json. label: how the tables and
    plots name it. unit: "" for a count or a name; "%" means the value is a fraction, shown
    in percent. type: the Python type of its value (any metric may also be None: unknown).
    decimals: of a mean of it in a table, and of one value of a float; None where it is no
    quantity.
    """

    name: str
    label: str
    unit: str
    type: type
    decimals: Optional[int]

    @property
    def scale(self):
        """The factor from the stored value to the shown one: 100 for a percentage."""
        return 100.0 if self.unit == "%" else 1.0

    def show(self, value):
        """One trial's ``value`` as text: a count whole, a float with the metric's decimals
        and unit (a fraction in percent), anything else as it is."""
        if self.type is int:
            return "%d" % value
        if self.type is float:
            text = "%.*f" % (self.decimals, value * self.scale)
            return "%s %s" % (text, self.unit) if self.unit else text
        return "%s" % (value,)


#: What :func:`caa_mi_experiment.metrics.compute_metrics` computes, in metrics.json's order:
#: Metric(name, label, unit, type, decimals). A mean of counts has 2 decimals, times and
#: lengths 1.
TRIAL_METRICS = (
    Metric("participant", "Participant", "", str, None),
    Metric("controller", "Controller", "", str, None),
    Metric("seed", "Seed", "", int, None),
    Metric("operator", "Operator", "", str, None),
    Metric("outcome", "Outcome", "", str, None),
    Metric("complete", "Complete", "", bool, None),
    Metric("timed_out", "Timed out", "", bool, None),
    Metric("completion_time_s", "Completion time", "s", float, 1),
    Metric("waypoints_total", "Waypoints", "", int, 2),
    Metric("waypoints_visited", "Waypoints visited", "", int, 2),
    Metric("waypoints_visited_events", "Waypoint visited events", "", int, 2),
    Metric("loa_switches", "LOA switches", "", int, 2),
    Metric("operator_switches", "Operator switches", "", int, 2),
    Metric("ai_switches", "AI switches", "", int, 2),
    Metric("system_switches", "System switches", "", int, 2),
    Metric("ai_switches_to_teleop_unavailable", "AI switches to teleop while unavailable", "",
           int, 2),
    Metric("ai_switches_to_teleop", "AI switches to teleop", "", int, 2),
    Metric("time_stop_s", "Time stopped", "s", float, 1),
    Metric("time_teleop_s", "Time in teleop", "s", float, 1),
    Metric("time_autonomy_s", "Time in autonomy", "s", float, 1),
    Metric("collisions", "Collisions", "", int, 2),
    Metric("path_length_m", "Path length", "m", float, 1),
    Metric("secondary_answers", "Secondary task: answers", "", int, 2),
    Metric("secondary_correct", "Secondary task: correct answers", "", int, 2),
    Metric("secondary_missed", "Secondary task: missed questions", "", int, 2),
    Metric("secondary_accuracy", "Secondary task: accuracy", "%", float, 1),
    Metric("time_unavailable_s", "Time unavailable", "s", float, 1),
    Metric("noise_windows", "Laser-noise windows", "s", list, None),
    Metric("secondary_windows", "Secondary-task windows", "s", list, None),
    Metric("controller_tick_rate_hz", "Controller tick rate", "Hz", float, 1),
)

#: What a NASA-TLX file gives per participant and controller (raw ratings 0-100).
TLX_METRICS = (
    Metric("tlx_raw", "NASA-TLX (raw)", "", float, 1),
    Metric("tlx_frustration", "NASA-TLX frustration", "", float, 1),
)

#: Every metric by name.
BY_NAME = OrderedDict((m.name, m) for m in TRIAL_METRICS + TLX_METRICS)
