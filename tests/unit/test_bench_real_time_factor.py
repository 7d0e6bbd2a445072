"""bench_real_time_factor's comparison (caa_mi_sim.bench_real_time_factor): trials paired by
participant and seed across real-time factors, the paired permutation test, the verdict per
factor, controller and metric, and what each run says about its speed and starved trials."""
import json

import pytest

from caa_mi_experiment.analysis.rows import trial_row, write_trials_csv
from caa_mi_sim import bench_real_time_factor as brtf


def test_pairs_are_matched_by_participant_and_seed_and_incomplete_trials_drop_out():
    reference = [{"participant": "1", "seed": 1001, "controller": "mi", "complete": True,
                  "ai_switches": 2},
                 {"participant": "2", "seed": 1002, "controller": "mi", "complete": True,
                  "ai_switches": 5},
                 {"participant": "3", "seed": 1003, "controller": "mi", "complete": True,
                  "ai_switches": 7}]
    other = [{"participant": "2", "seed": 1002, "controller": "mi", "complete": True,
              "ai_switches": 6},
             {"participant": "1", "seed": 1001, "controller": "mi", "complete": True,
              "ai_switches": 3},
             {"participant": "3", "seed": 1003, "controller": "mi", "complete": False,
              "ai_switches": 0},
             {"participant": "1", "seed": 1001, "controller": "caa_mi", "complete": True,
              "ai_switches": 9}]
    assert brtf.paired_values(reference, other, "mi", "ai_switches") == ([2, 5], [3, 6])


def test_a_consistent_shift_within_pairs_is_found_where_independent_samples_miss_it():
    # Wide between participants, +3% within every pair: the paired test sees the shift.
    reference = [100.0, 150.0, 200.0, 250.0, 300.0, 120.0, 180.0, 220.0, 270.0, 330.0]
    shifted = [v * 1.03 for v in reference]
    paired = brtf.compare_pairs(reference, shifted)
    assert paired["p"] < 0.05 and not paired["agree"]
    assert paired["relative"] == pytest.approx(0.03)
    from caa_mi_sim.bench_equivalence import permutation_p
    assert permutation_p(shifted, reference) > 0.5  # the same samples taken as independent


def test_noise_within_pairs_agrees_and_a_large_mean_difference_does_not():
    reference = [4, 6, 3, 8, 5, 7, 2, 6, 5, 4]
    jittered = [5, 5, 4, 7, 5, 8, 2, 5, 6, 4]
    assert brtf.compare_pairs(reference, jittered)["agree"]
    doubled = [2 * v for v in reference]
    verdict = brtf.compare_pairs(reference, doubled)
    assert not verdict["agree"] and verdict["relative"] == pytest.approx(1.0)


def test_unequal_or_too_few_pairs_are_refused():
    with pytest.raises(ValueError, match="same length"):
        brtf.compare_pairs([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="at least 2 pairs"):
        brtf.compare_pairs([1], [1])


def _run(directory, ai_switches, achieved, retried=(), starved=False):
    rows = []
    for participant, (mi, caa_mi) in enumerate(ai_switches, start=1):
        for order, (controller, switches) in enumerate((("mi", mi), ("caa_mi", caa_mi)), 1):
            bag = "trials/p%02d_%s/trial.bag" % (participant, controller)
            metrics = {"participant": str(participant), "controller": controller,
                       "seed": 1000 + participant, "complete": True,
                       "completion_time_s": 220.0 + participant, "loa_switches": 6,
                       "ai_switches": switches, "starved": starved,
                       "run": {"real_time_factor_achieved": achieved}}
            (directory / bag).parent.mkdir(parents=True)
            (directory / bag).with_name("metrics.json").write_text(json.dumps(metrics))
            rows.append(trial_row(metrics, order=order, bag=bag))
    write_trials_csv(rows, str(directory / "trials.csv"))
    (directory / "summary.json").write_text(json.dumps({"failed": [], "retried": list(retried)}))


def test_runs_compare_against_the_first_factor_and_report_their_speed(tmp_path):
    directories = {}
    base = [(2, 1), (3, 2), (4, 1), (2, 2)]
    for factor, switches, achieved in ((1.0, base, 0.98), (3.0, base, 1.6),
                                       (0.0, [(m + 4, c) for m, c in base], 5.2)):
        directories[factor] = tmp_path / ("rtf_%g" % factor)
        directories[factor].mkdir()
        _run(directories[factor], switches, achieved,
             [{"trial": "p01_mi", "attempts": 2,
               "reasons": ["the trial starved: ..."]}] if factor == 0 else ())
    comparison, left_out = brtf.compare_factors({f: str(d) for f, d in directories.items()})
    assert list(comparison) == ["3", "flat out (0)"] and left_out == {}
    assert comparison["3"]["mi"]["ai_switches"]["agree"]
    assert not comparison["flat out (0)"]["mi"]["ai_switches"]["agree"]
    assert comparison["flat out (0)"]["caa_mi"]["ai_switches"]["agree"]
    assert brtf.agreement(comparison) == "not on flat out (0) mi AI switches"
    table = brtf.comparison_markdown(comparison, 1.0)
    assert "| flat out (0) | mi | AI switches | 2.75 (0.96) | 6.75 (0.96) | 4 |" in table
    summary = brtf._run_summary(str(directories[0.0]))
    assert summary["trials"] == 8 and summary["redone_starved"] == 1
    assert summary["achieved"]["median"] == pytest.approx(5.2)


def test_a_factor_whose_trials_starved_is_left_out_and_said_so(tmp_path, capsys):
    """Flat out, every trial starved: never compared, and the benchmark says why; a factor
    whose run left no trials.csv at all (every trial failed) is left out too."""
    base = [(2, 1), (3, 2), (4, 1), (2, 2)]
    for factor, starved in ((1, False), (3, False), (0, True)):
        (tmp_path / ("rtf_%d" % factor)).mkdir()
        _run(tmp_path / ("rtf_%d" % factor), base, 5.0 if factor == 0 else factor,
             starved=starved)
    figures = tmp_path / "figures.json"
    argv = ["--participants", "4", "--out", str(tmp_path), "--compare-only",
            "--json", str(figures)]
    assert brtf.main(argv) == 0
    table = (tmp_path / "real_time_factor.md").read_text()
    assert "| flat out (0) |" not in table and "| 3 | mi | AI switches |" in table
    assert "Left out, too few finished trials that did not starve: flat out (0) (0 " \
        "unstarved pairs)" in table
    assert "- real-time factor flat out (0): 8 trials, achieved 5.00-5.00 (median 5.00); 8 " \
        "starved" in table
    recorded = json.loads(figures.read_text())
    assert recorded["compared"] == 6 and recorded["left_out"].startswith("flat out (0)")
    (tmp_path / "rtf_3" / "trials.csv").unlink()
    (tmp_path / "rtf_0" / "trials.csv").unlink()
    assert brtf.main(argv) == 1
    assert "no factor could be compared with 1: 3 (0 unstarved pairs); flat out (0) (0 " \
        "unstarved pairs)" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--factors", "1"], "at least two"), (["--factors", "1", "-3"], ">= 0"),
    (["--factors", "3", "3.0"], "given twice"), (["--participants", "1"], ">= 2")])
def test_bad_arguments_are_refused(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        brtf.parse_args(argv)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err


def test_each_factor_runs_on_local_workers_or_a_cluster_and_keep_resumes(tmp_path,
                                                                        monkeypatch):
    """--scheduler replaces --jobs in every factor's run_experiment; without --keep each
    factor's directory is emptied first, with it the finished trials stay for run_experiment
    to skip."""
    args = brtf.parse_args(["--participants", "4", "--timeout", "300"])
    local = brtf.experiment_command(args, 3.0, "/x/rtf_3")
    assert local[local.index("--jobs") + 1] == "2" and "--scheduler" not in local
    assert local[local.index("--real-time-factor") + 1] == "3"
    assert local[local.index("--timeout") + 1] == "300.0" and "--no-baseline" in local
    cluster = brtf.experiment_command(brtf.parse_args(["--scheduler", "tcp://h:8786"]), 0.0,
                                      "/x/rtf_0")
    assert cluster[cluster.index("--scheduler") + 1] == "tcp://h:8786"
    assert "--jobs" not in cluster
    monkeypatch.setattr(brtf, "run_measured", lambda command: (0, 1.0, {"cpu": 2.0}))
    for argv, kept in (([], False), (["--keep"], True)):
        directory = tmp_path / "rtf_1"
        directory.mkdir(exist_ok=True)
        (directory / "finished").write_text("a trial")
        cost = brtf._run_experiment(brtf.parse_args(argv), 1.0, str(directory))
        assert cost == {"wall_s": 1.0, "cpu_s": 2.0, "exit_status": 0}
        assert (directory / "finished").exists() is kept
