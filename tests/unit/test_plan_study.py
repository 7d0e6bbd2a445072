"""plan_study (caa_mi_sim.plan_study): the pools it simulates per protocol on the Dask
engine (a fake trial task here), its power outputs and their provenance, resuming, and its
refusals."""
import csv
import json
import random

import pytest

from caa_mi_sim import plan_study as ps
from caa_mi_sim import trial_task as tt

pytestmark = pytest.mark.slow  # local Dask clusters


def _value(args, option):
    return args[args.index(option) + 1] if option in args else None


def fake_trial(spec):
    """A trial whose MI hands the robot to an away operator 0-3 times (drawn from its seed)
    and CAA-MI never; a longer secondary task lengthens it."""
    args = spec["args"]
    controller, seed = _value(args, "--controller"), int(_value(args, "--seed"))
    rng = random.Random("%d-%s" % (seed, controller))
    duration = float(_value(args, "--secondary-duration") or 60)
    metrics = {"participant": _value(args, "--participant"), "controller": controller,
               "seed": seed, "operator": "simulated", "outcome": "completed",
               "protocol_overlap": _value(args, "--overlap") or "nested",
               "complete": True, "timed_out": False,
               "completion_time_s": 200.0 + duration / 2 + rng.gauss(0, 10),
               "waypoints_visited": 6, "loa_switches": rng.randint(3, 8),
               "operator_switches": rng.randint(1, 4), "ai_switches": rng.randint(1, 5),
               "ai_switches_to_teleop_unavailable": 0 if controller == "caa_mi"
               else rng.randint(0, 3), "time_teleop_s": 40.0, "time_autonomy_s": 160.0,
               "collisions": 0, "path_length_m": 66.0, "secondary_answers": 10,
               "secondary_correct": rng.randint(6, 10), "secondary_accuracy": 0.8,
               # As if participants beyond 6 were simulated after a new commit.
               "run": {"commit": "c1" if int(_value(args, "--participant")) <= 6 else "c2"}}
    return tt.task_result("completed", metrics=metrics, wall_s=0.01,
                          files={"metrics.json": json.dumps(metrics).encode()})


def test_two_protocols_give_power_per_size_with_the_population_named(tmp_path, capsys):
    out = tmp_path / "study"
    argv = ["--participants", "4,8,16", "--vary", "secondary_duration=30,90", "--pool", "6",
            "--jobs", "2", "--population", "uncalibrated", "--out", str(out)]
    assert ps.main(argv, task=fake_trial) == 0, capsys.readouterr().err
    printed = capsys.readouterr()
    assert "not fitted to the paper" in printed.err
    for name in ps.FILES:
        assert (out / name).is_file(), name
    with open(out / "power.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 2 * 3 * 2
    assert {r["protocol"] for r in rows} == {"secondary_duration=30", "secondary_duration=90"}
    assert all(r["pool"] == "6" and r["resamples"] == "1000" for r in rows)
    # MI hands over to an away operator in most trials, CAA-MI never: power rises with n.
    t_power = [float(r["power"]) for r in rows
               if r["protocol"] == "secondary_duration=30" and r["test"] == "ttest"]
    assert t_power == sorted(t_power) and t_power[-1] > 0.9
    record = json.loads((out / "power.json").read_text())
    assert record["engine"] == "lockstep" and record["population"]["name"] == "uncalibrated"
    assert record["population"]["fitted_to"] is None and record["commit"]
    markdown = (out / "power.md").read_text()
    assert "**not a fitted population**" in markdown and "smallest n for 80% power" in markdown
    for protocol in record["protocols"]:
        assert protocol["effect"]["mean_difference"] < 0
        assert (out / "pool_secondary_duration" / ("vary_" + protocol["name"].replace(
            "=", "_")) / "trials.csv").is_file()
    # A larger pool runs only the new participants; the finished ones are kept.
    argv[argv.index("--pool") + 1] = "8"
    assert ps.main(argv, task=fake_trial) == 0
    assert "24 finished already (skipped), 8 to run" in capsys.readouterr().out
    assert all(p["pool"] == 8 for p in json.loads((out / "power.json").read_text())[
        "protocols"])
    # The pools name the commits their trials ran at, beside the estimate's.
    assert all(p["simulated_at"] == ["c1", "c2"] for p in json.loads(
        (out / "power.json").read_text())["protocols"])
    assert "simulated at commit c1, c2; the power estimated at commit " in \
        (out / "power.md").read_text()


def test_a_secondary_endpoint_on_the_default_protocol_with_the_fitted_population(tmp_path,
                                                                                 capsys):
    out = tmp_path / "study"
    assert ps.main(["--endpoint", "completion_time_s", "--participants", "4,8", "--pool", "4",
                    "--jobs", "1", "--out", str(out)], task=fake_trial) == 0, \
        capsys.readouterr().err
    printed = capsys.readouterr()
    assert "not fitted" not in printed.err
    markdown = (out / "power.md").read_text()
    assert "fitted to the paper's mi and baseline by calibrate_population" in markdown
    assert "Holm-adjusted among the secondary metrics" in markdown
    assert "| default | 4 |" in markdown and "not within 8" in markdown


def test_protocols_by_name_pass_their_value_to_every_trial(tmp_path, capsys):
    out = tmp_path / "study"
    assert ps.main(["--participants", "2,4", "--vary", "overlap=nested,independent",
                    "--pool", "3", "--jobs", "1", "--out", str(out)], task=fake_trial) == 0, \
        capsys.readouterr().err
    names = [p["name"] for p in json.loads((out / "power.json").read_text())["protocols"]]
    assert names == ["overlap=nested", "overlap=independent"]
    assert (out / "pool_overlap" / "sweep.md").is_file()
    for value in ("nested", "independent"):
        settings = json.loads((out / "pool_overlap" / ("vary_overlap_" + value) / "trials" /
                               "p01_mi" / "metrics.json").read_text())
        assert settings["protocol_overlap"] == value


@pytest.mark.parametrize("argv, message", [
    (["--resamples", "100"], "--resamples must be >= 1000"),
    (["--participants", "1,8"], "each n must be >= 2"),
    (["--participants", "8,x"], "comma-separated whole numbers"),
    (["--vary", "noise_period=10", "--vary", "noise_period=20"], "each NAME once"),
    (["--vary", "colour=1"], "unknown parameter"),
    (["--endpoint", "speed"], "invalid choice"),
    (["--pool", "1"], "--pool must be 2 to 999"),
    (["--pool", "1000"], "--pool must be 2 to 999"),
    # Protocols that no trial could lay out, refused before any is simulated.
    (["--vary", "noise_windows=1,4"], "--vary noise_windows=4 cannot be laid out: overlap "
                                      "nested: 4 windows of 15 s do not fit"),
    (["--vary", "secondary_duration=60,3"], "--vary secondary_duration=3 cannot be laid out"),
    (["--waypoints", "1", "--vary", "overlap=nested,area"],
     "--vary overlap=area cannot be laid out: overlap area: 1 noise windows need as many legs")])
def test_bad_arguments_are_refused(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        ps.parse_args(argv)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
