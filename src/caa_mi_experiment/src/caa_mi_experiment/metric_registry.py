"""The one registry of the metrics: each one's name, label, unit, type, decimals and meaning.

What names a metric elsewhere is derived from it: metrics.json's keys and their order
(:data:`caa_mi_experiment.metrics.METRIC_KEYS`), the types of trials.csv's columns
(:mod:`caa_mi_experiment.analysis.rows`), the labels, units, scales and decimals of the
paper's table, its plots and sweeps (:data:`caa_mi_experiment.analysis.stats.METRICS` and
``TLX_METRICS``), how run_trial's summary shows one trial's value (:meth:`Metric.show`),
and the table of docs/reference/metrics.md (scripts/metrics_table.py). Which metrics a
table shows, in which order, is the table's own choice.
"""
from collections import OrderedDict
from typing import NamedTuple, Optional


class Metric(NamedTuple):
    """One metric.

    name: its key in metrics.json, trials.csv and summary.json. label: how the tables and
    plots name it. unit: "" for a count or a name; "%" means the value is a fraction, shown
    in percent. type: the Python type of its value (any metric may also be None: unknown).
    decimals: of a mean of it in a table, and of one value of a float; None where it is no
    quantity. meaning: what it measures, in a sentence (the docs' table shows it).
    """

    name: str
    label: str
    unit: str
    type: type
    decimals: Optional[int]
    meaning: str = ""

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
#: Metric(name, label, unit, type, decimals, meaning). A mean of counts has 2 decimals,
#: times and lengths 1. "During the trial" is from its trial_start event to its trial_end
#: event (the bag's last message without one); times are sim time.
TRIAL_METRICS = (
    Metric("participant", "Participant", "", str, None, "the participant, from the trial's "
           "info (caa_mi_msgs/TrialInfo)"),
    Metric("controller", "Controller", "", str, None, "mi or caa_mi (baseline for a "
           "secondary-task-only session), from the info"),
    Metric("seed", "Seed", "", int, None, "the seed that drew the trial's schedule, from the "
           "info"),
    Metric("operator", "Operator", "", str, None, "human or simulated, from the info"),
    Metric("protocol_overlap", "Noise against the secondary task", "", str, None, "how the "
           "trial's laser-noise windows lie against its secondary task (nested, partial, "
           "independent or area), from the schedule in the info"),
    Metric("protocol_noise_windows", "Noise windows planned", "", int, 0, "the laser-noise "
           "windows the trial's schedule has, from the info"),
    Metric("protocol_noise_period", "Noise window length", "s", float, 1, "s of each "
           "laser-noise window, from the info"),
    Metric("protocol_secondary_duration", "Secondary-task length", "s", float, 1, "s of the "
           "secondary task, from the info"),
    Metric("protocol_max_rotation", "Secondary-task difficulty", "deg", float, 0, "the largest "
           "rotation of the secondary task's pairs, from the info"),
    Metric("outcome", "Outcome", "", str, None, "the trial_end event's detail: completed, "
           "timed_out or interrupted; interrupted when the bag has no trial_end"),
    Metric("complete", "Complete", "", bool, None, "the bag holds the whole trial, to its end "
           "(completed or timed out); false for an interrupted one, whose metrics cover only "
           "what was run"),
    Metric("timed_out", "Timed out", "", bool, None, "the outcome is timed_out"),
    Metric("completion_time_s", "Completion time", "s", float, 1, "trial_start to trial_end "
           "(to the bag's last message without one)"),
    Metric("waypoints_total", "Waypoints", "", int, 2, "the waypoints the info names"),
    Metric("waypoints_visited", "Waypoints visited", "", int, 2, "recomputed from the ground "
           "truth during the trial with the info's radius (caa_mi_experiment.trial."
           "WaypointTracker); unknown when the bag has no waypoint positions"),
    Metric("waypoints_visited_events", "Waypoint visited events", "", int, 2, "the director's "
           "waypoint_visited events during the trial, which should agree with the above"),
    Metric("loa_switches", "LOA switches", "", int, 2, "loa_state messages during the trial "
           "whose level differs from their previous level (the mixer's start-up state is no "
           "switch)"),
    Metric("operator_switches", "Operator switches", "", int, 2, "those switches the operator "
           "made"),
    Metric("ai_switches", "AI switches", "", int, 2, "those switches the AI (the fuzzy "
           "controller) made"),
    Metric("system_switches", "System switches", "", int, 2, "those switches the system made "
           "(a stop on a lost link, an e-stop, the director)"),
    Metric("ai_switches_to_teleop_unavailable", "AI switches to teleop while unavailable", "",
           int, 2, "AI switches into teleop while the latest availability state was "
           "UNAVAILABLE (a sample older than the controller's availability timeout reads as "
           "unknown, as the controller reads it)"),
    Metric("ai_switches_to_teleop", "AI switches to teleop", "", int, 2, "AI switches into "
           "teleop"),
    Metric("ai_switches_to_autonomy", "AI switches to autonomy", "", int, 2, "AI switches "
           "into autonomy"),
    Metric("ai_switches_in_noise", "AI switches in laser noise", "", int, 2, "AI switches "
           "made while the laser noise was active (each AI switch counts in the first of "
           "this and the next three situations that held at it)"),
    Metric("ai_switches_operator_away", "AI switches, operator unavailable", "", int, 2,
           "AI switches made while the availability state was UNAVAILABLE, outside laser "
           "noise"),
    Metric("ai_switches_operator_driving", "AI switches, operator driving", "", int, 2,
           "AI switches out of teleop while the operator's stick asked for motion "
           "(cmd_vel_teleop other than zero, at most 0.5 s old), outside noise and "
           "unavailability; unknown when the bag has no cmd_vel_teleop"),
    Metric("ai_switches_hands_off", "AI switches, hands off", "", int, 2, "the other AI "
           "switches: no noise, the operator not unavailable and not driving; unknown when "
           "the bag has no cmd_vel_teleop"),
    Metric("time_stop_s", "Time stopped", "s", float, 1, "time in stop during the trial "
           "(before the first loa_state, the level is its previous level)"),
    Metric("time_teleop_s", "Time in teleop", "s", float, 1, "time in teleop during the "
           "trial"),
    Metric("time_autonomy_s", "Time in autonomy", "s", float, 1, "time in autonomy during "
           "the trial"),
    Metric("collisions", "Collisions", "", int, 2, "the increase of the cumulative collision "
           "count during the trial"),
    Metric("path_length_m", "Path length", "m", float, 1, "the ground-truth path during the "
           "trial, leaving out any step over 1 m in one sample (a pose reset is not distance "
           "driven)"),
    Metric("secondary_answers", "Secondary task: answers", "", int, 2, "secondary-task "
           "answers during the trial"),
    Metric("secondary_correct", "Secondary task: correct answers", "", int, 2, "correct ones "
           "among them"),
    Metric("secondary_missed", "Secondary task: missed questions", "", int, 2, "questions "
           "that timed out unanswered during the trial"),
    Metric("secondary_accuracy", "Secondary task: accuracy", "%", float, 1, "correct answers "
           "over answers; unknown without answers"),
    Metric("time_unavailable_s", "Time unavailable", "s", float, 1, "time the availability "
           "state was UNAVAILABLE during the trial (each sample holds until the next, for the "
           "availability timeout at most)"),
    Metric("noise_windows", "Laser-noise windows", "s", list, None, "[start, end] in trial "
           "time of each laser-noise period (laser_noise/active true) overlapping the trial; "
           "end unknown when still open at the trial's end"),
    Metric("secondary_windows", "Secondary-task windows", "s", list, None, "[start, end] in "
           "trial time of each secondary-task session (its start to end events) overlapping "
           "the trial"),
    Metric("controller_tick_rate_hz", "Controller tick rate", "Hz", float, 1, "controller "
           "diagnostics per second of sim time during the trial: shows the controller kept "
           "its rate in sim time; unknown for a trial of zero length"),
    Metric("availability_max_age_s", "Availability's longest silence", "s", float, 2,
           "the longest time during the trial without an availability message while its "
           "publisher was alive (from the trial's start or the message before it to each "
           "message, and between them), in sim time: how old the controller's input got; "
           "unknown without availability during the trial"),
    Metric("navigation_rate_hz", "Robot navigation's command rate", "Hz", float, 2,
           "the robot's navigation's velocity commands (cmd_vel_nav) per second of sim time "
           "while its goal was active (move_base/status): shows it kept its 5 Hz; unknown "
           "without those topics or with under 5 s of active goal"),
    Metric("expert_rate_hz", "Expert's command rate", "Hz", float, 2, "the same for the "
           "expert (cmd_vel_expert while expert_move_base/status had an active goal)"),
    Metric("starved", "Starved", "", bool, None, "a node fell behind: the controller ticked "
           "below 4.9 Hz of sim time (a controller trial whose bag has its diagnostics), "
           "availability was silent longer than the controller's availability timeout (1 s) "
           "while its publisher was alive, or, with a simulated operator, the robot's "
           "navigation or the expert sent under 4 commands a second (80% of their rate). "
           "run_experiment runs a starved trial again and never counts it; analyze excludes "
           "it"),
)

#: What a NASA-TLX file gives per participant and controller (raw ratings 0-100).
TLX_METRICS = (
    Metric("tlx_raw", "NASA-TLX (raw)", "", float, 1, "the mean of the six raw NASA-TLX "
           "ratings"),
    Metric("tlx_frustration", "NASA-TLX frustration", "", float, 1, "the frustration scale's "
           "raw rating"),
)

#: Every metric by name.
BY_NAME = OrderedDict((m.name, m) for m in TRIAL_METRICS + TLX_METRICS)
