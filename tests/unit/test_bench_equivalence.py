"""bench_equivalence's comparison (caa_mi_sim.bench_equivalence): the permutation test, the
relative difference and the verdict per metric, from two experiments' trials.csv."""
import pytest

from caa_mi_experiment.analysis.rows import trial_row, write_trials_csv
from caa_mi_sim import bench_equivalence as be


def test_the_same_samples_agree_and_shifted_ones_do_not():
    same = be.compare({"ros": [10, 11, 12, 13, 14], "lockstep": [14, 12, 10, 13, 11]})
    assert same["agree"] and same["relative"] == 0.0 and same["p"] == pytest.approx(1.0)
    shifted = be.compare({"ros": [10, 11, 12, 13, 14], "lockstep": [20, 21, 22, 23, 24]})
    assert not shifted["agree"] and shifted["p"] < 0.05
    assert shifted["relative"] == pytest.approx(10 / 12)


def test_means_within_the_tolerance_but_not_beyond_it():
    # Wide samples: no test can tell them apart, so the means decide.
    ros, close, far = [50, 150, 60, 140, 100], [55, 155, 65, 145, 105], [65, 165, 75, 155, 115]
    assert be.compare({"ros": ros, "lockstep": close})["agree"]  # +5%
    verdict = be.compare({"ros": ros, "lockstep": far})
    assert verdict["p"] > 0.05 and not verdict["agree"]  # +15%


def test_a_metric_zero_on_both_agrees_and_zero_on_one_does_not():
    assert be.compare({"ros": [0, 0, 0], "lockstep": [0, 0, 0]})["agree"]
    one = be.compare({"ros": [0, 0, 0], "lockstep": [0, 1, 0]})
    assert not one["agree"] and be._percent(one["relative"]) == "n/a"


def test_too_few_trials_are_refused():
    with pytest.raises(ValueError, match="at least 2 trials per engine"):
        be.compare({"ros": [1.0], "lockstep": [1.0, 2.0]})


def _experiment(directory, times):
    rows = []
    for participant, (mi, caa_mi) in enumerate(times, start=1):
        for order, (controller, time) in enumerate((("mi", mi), ("caa_mi", caa_mi)), 1):
            metrics = {"participant": str(participant), "controller": controller,
                       "seed": 1000 + participant, "complete": True,
                       "completion_time_s": time, "loa_switches": 4, "ai_switches": 1,
                       "ai_switches_to_teleop_unavailable": 0, "time_autonomy_s": time / 2,
                       "secondary_correct": 7}
            rows.append(trial_row(metrics, order=order, bag="b"))
    directory.mkdir()
    write_trials_csv(rows, str(directory / "trials.csv"))


def test_two_experiments_compare_per_controller_and_the_table_says_where_they_differ(tmp_path):
    _experiment(tmp_path / "ros", [(200, 210), (220, 190), (205, 215)])
    _experiment(tmp_path / "lockstep", [(202, 300), (221, 310), (207, 320)])
    comparison = be.compare_experiments({e: str(tmp_path / e) for e in be.ENGINES})
    assert list(comparison) == ["mi", "caa_mi"]
    assert [m for m, _ in be.METRICS] == list(comparison["mi"])
    assert comparison["mi"]["completion_time_s"]["agree"]
    assert not comparison["caa_mi"]["completion_time_s"]["agree"]
    table = be.comparison_markdown(comparison)
    assert "| caa_mi | completion time (s) | 205.00 (13.23) | 310.00 (10.00) |" in table
    assert table.rstrip().endswith("not on caa_mi completion time (s); caa_mi time in "
                                   "autonomy (s)")
