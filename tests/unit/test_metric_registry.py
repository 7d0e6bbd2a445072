"""The one metric registry: what compute_metrics returns, trials.csv's column types, the paper's
table and run_trial's summary all follow it."""
import pytest

from caa_mi_experiment import metrics as m
from caa_mi_experiment.analysis import rows, stats
from caa_mi_experiment.metric_registry import BY_NAME, TLX_METRICS, TRIAL_METRICS, Metric
from caa_mi_experiment.metrics import compute_metrics
from caa_mi_experiment.trial import draw_schedule
from caa_mi_experiment.trial_bag import (AvailabilitySample, DiagnosticsSample, Event,
                                         GoalActivity, LoaChange, NoiseSample, Position,
                                         SecondaryEvent, TeleopCommand, TrialRecord)
from caa_mi_sim import run_trial


def full_record():
    """A trial in which every metric has a value: waypoints, an answer, diagnostics..."""
    return TrialRecord(
        participant="P1", controller="mi", seed=3, operator="simulated",
        schedule_yaml=draw_schedule(3).to_yaml(), waypoint_names=["A"], waypoint_radius=0.5,
        waypoints=[("A", 1.0, 0.0)],
        start_time=0.0, end_time=10.0,
        events=[Event(0.0, "trial_start"), Event(10.0, "trial_end", "completed")],
        loa=[LoaChange(0.0, 1, 1, 2), LoaChange(4.0, 2, 1, 1)],
        availability=[AvailabilitySample(1.0, 2, 50.0, 50.0)],
        diagnostics=[DiagnosticsSample(t / 5, 0.1, 0.1, 0) for t in range(50)],
        noise=[NoiseSample(2.0, True), NoiseSample(3.0, False)],
        secondary=[SecondaryEvent(5.0, m.EventType.START), SecondaryEvent(6.0, m.EventType.ANSWER,
                                                                          True, 1, 1)],
        positions=[Position(t / 10, t / 10, 0.0) for t in range(20)],
        teleop=[TeleopCommand(t / 20, 0.2, 0.0) for t in range(200)],
        navigation_status=[GoalActivity(t / 5, True) for t in range(51)],
        navigation_commands=[t / 5 for t in range(50)],
        expert_status=[GoalActivity(t / 5, True) for t in range(51)],
        expert_commands=[t / 5 for t in range(50)])


def test_the_registry_is_well_formed():
    names = [metric.name for metric in TRIAL_METRICS + TLX_METRICS]
    assert len(names) == len(set(names)) == len(BY_NAME)
    for metric in BY_NAME.values():
        assert metric.type in (str, bool, int, float, list), metric
        assert metric.label and metric.label[0].isupper(), metric
        # Every quantity has its decimals; a percentage is a fraction, so a float.
        assert (metric.decimals is None) == (metric.type in (str, bool, list)
                                             or metric.name == "seed"), metric
        assert metric.unit != "%" or metric.type is float, metric


def test_compute_metrics_returns_the_registry_in_order_and_of_its_types():
    assert m.METRIC_KEYS == tuple(metric.name for metric in TRIAL_METRICS)
    computed = compute_metrics(full_record())
    assert list(computed) == list(m.METRIC_KEYS)
    for key, value in computed.items():
        assert type(value) is BY_NAME[key].type, (key, value)


def test_trials_csv_column_types_come_from_the_registry():
    assert rows.COLUMN_TYPES["order"] is int and rows.COLUMN_TYPES["bag"] is str
    for column in rows.TRIAL_COLUMNS:
        if column not in ("order", "bag"):
            assert rows.COLUMN_TYPES[column] is BY_NAME[column].type, column
            # trial_row types each value as the registry says ("1" -> 1, 1.0, True, "1").
            assert type(rows.trial_row({column: "1"})[column]) is BY_NAME[column].type, column
    # The types trials.csv had before the registry (and the protocol's columns since): the
    # file reads back as it did.
    by_type = {}
    for column, kind in rows.COLUMN_TYPES.items():
        by_type.setdefault(kind.__name__, []).append(column)
    assert by_type == {
        "str": ["participant", "controller", "protocol_overlap", "bag"],
        "bool": ["timed_out", "complete", "starved"],
        "int": ["seed", "protocol_noise_windows", "waypoints_visited", "loa_switches",
                "operator_switches", "ai_switches",
                "ai_switches_to_teleop_unavailable", "ai_switches_to_teleop",
                "ai_switches_to_autonomy", "ai_switches_in_noise", "ai_switches_operator_away",
                "ai_switches_operator_driving", "ai_switches_hands_off", "collisions",
                "secondary_answers", "secondary_correct", "order"],
        "float": ["protocol_noise_period", "protocol_secondary_duration",
                  "protocol_max_rotation", "completion_time_s", "time_teleop_s",
                  "time_autonomy_s", "path_length_m", "secondary_accuracy"]}


def test_the_papers_table_takes_labels_units_and_decimals_from_the_registry():
    assert all(stats.METRICS[name] is BY_NAME[name] for name in stats.METRICS)
    assert list(stats.TLX_METRICS.values()) == list(TLX_METRICS)
    for name in list(stats.BASELINE_METRICS) + [k for c in stats.PAPER.values() for k in c]:
        assert name in stats.METRICS, name
    assert set(rows.BASELINE_COLUMNS) - {"order", "bag"} <= set(BY_NAME)
    summary = stats.summarize([rows.trial_row(dict(compute_metrics(full_record())))])
    for entry in summary["metrics"]:
        metric = BY_NAME[entry["metric"]]
        assert (entry["label"], entry["unit"], entry["decimals"]) == (
            metric.label, metric.unit, metric.decimals)
    accuracy = next(e for e in summary["metrics"] if e["metric"] == "secondary_accuracy")
    assert accuracy["by_controller"]["mi"]["mean"] == 100.0  # 1 of 1, in percent


@pytest.mark.parametrize("name, value, text", [
    ("completion_time_s", 120.04, "120.0 s"), ("path_length_m", 3.25, "3.2 m"),
    ("secondary_accuracy", 2 / 3, "66.7 %"), ("loa_switches", 3, "3"),
    ("outcome", "timed_out", "timed_out"), ("tlx_raw", 41.666, "41.7"),
])
def test_one_value_is_shown_as_the_registry_says(name, value, text):
    assert BY_NAME[name].show(value) == text


def test_a_metric_of_a_table_scales_only_a_percentage():
    assert BY_NAME["secondary_accuracy"].scale == 100.0
    assert Metric("x", "X", "s", float, 1).scale == 1.0


def test_run_trials_summary_warns_of_a_starved_trial(capsys):
    metrics = dict(compute_metrics(full_record()), starved=True, controller_tick_rate_hz=3.9,
                   run={"wall_time_s": 12.34, "real_time_factor_achieved": 2.5})
    run_trial.print_summary(metrics, "/x/out")
    assert "warning: this trial starved: the controller ticked at 3.9 Hz" in \
        capsys.readouterr().out
    run_trial.print_summary(dict(metrics, starved=False), "/x/out")
    assert "starved" not in capsys.readouterr().out


def test_run_trials_summary_shows_the_registrys_values(capsys):
    assert {key for key, _ in run_trial.SUMMARY} <= set(BY_NAME)
    metrics = dict(compute_metrics(full_record()), secondary_accuracy=None,
                   run={"wall_time_s": 12.34, "real_time_factor_achieved": 2.5})
    run_trial.print_summary(metrics, "/x/out")
    assert capsys.readouterr().out == (
        "trial: participant P1, controller mi, seed 3\n"
        "  outcome                                completed\n"
        "  completion time                        10.0 s\n"
        "  waypoints visited                      1\n"
        "  LOA switches                           1\n"
        "    by the operator                      1\n"
        "    by the AI                            0\n"
        "  AI switches to teleop, operator away   0\n"
        "  time in teleop                         4.0 s\n"
        "  time in autonomy                       6.0 s\n"
        "  collisions                             0\n"
        "  path length                            1.9 m\n"
        "  secondary-task answers                 1\n"
        "    correct                              1\n"
        "    accuracy                             n/a\n"
        "  wall time                              12.3 s (real-time factor 2.5)\n"
        "files: /x/out/{trial.bag, metrics.json, timeline.png, participant.yaml, launch.log}\n")
