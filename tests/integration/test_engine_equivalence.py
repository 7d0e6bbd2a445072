"""The small version of bench_equivalence: two participants' short trials of both controllers
on both engines (run_experiment with --jobs 2 on each), compared. Too few trials for the
permutation test to mean much, so it checks what must hold trial by trial: every trial of
both engines completes, visits the same waypoints, and takes about as long on each engine,
and the comparison is written. About 3 minutes on 2 cores.

Its operators hand the robot over at once and never take it back: on a one-waypoint trial a
single takeover, which the engines' message timing may draw differently, doubles a trial's
time, and the fitted population's operators take over often. What is compared is then the
engines' driving."""
import json
import subprocess

import pytest
import yaml

from caa_mi.own_master import ros_environment
from caa_mi_experiment.analysis.rows import read_trials_csv
from caa_mi_sim.operator_profile import population_path

from processes import workspace_ready

TIMEOUT_S = 1500


def _hands_off_population(path):
    """The default population, its operators handing over at once and never taking over."""
    with open(population_path(""), encoding="utf-8") as stream:
        population = yaml.safe_load(stream)
    population.pop("provenance", None)
    population.update(autonomy_preference=[1.0, 1.0], handover_probability=[1.0, 1.0],
                      takeover_probability=[0.0, 0.0])
    path.write_text(yaml.safe_dump(population))
    return str(path)


@pytest.fixture(scope="module")
def equivalence(tmp_path_factory):
    """bench_equivalence run once for the module: (its directory, {engine: {(participant,
    controller): trials.csv row}}, its figures)."""
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    tmp_path = tmp_path_factory.mktemp("equivalence")
    out = tmp_path / "equivalence"
    figures = tmp_path / "figures.json"
    command = ["rosrun", "caa_mi_sim", "bench_equivalence", "--participants", "2",
               "--waypoints", "1", "--timeout", "240", "--jobs", "2", "--out", str(out),
               "--json", str(figures), "--population",
               _hands_off_population(tmp_path / "population.yaml")]
    proc = subprocess.run(command, env=ros_environment(str(tmp_path / "ros")),
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-6000:]
    rows = {engine: {(r["participant"], r["controller"]): r
                     for r in read_trials_csv(str(out / engine / "trials.csv"))}
            for engine in ("ros", "lockstep")}
    return out, rows, json.loads(figures.read_text())


def test_both_engines_run_the_same_trials_and_the_comparison_is_written(equivalence):
    out, rows, recorded = equivalence
    assert sorted(rows["ros"]) == sorted(rows["lockstep"]) == [
        ("1", "caa_mi"), ("1", "mi"), ("2", "caa_mi"), ("2", "mi")]
    for key, lockstep in rows["lockstep"].items():
        assert lockstep["complete"] and not lockstep["timed_out"], key
        assert lockstep["waypoints_visited"] == 1, key
    assert recorded["compared"] == 12 and set(recorded["comparison"]) == {"mi", "caa_mi"}
    assert recorded["cost"]["lockstep"]["wall_s"] > 0 and recorded["cost"]["ros"]["cpu_s"] > 0
    table = (out / "equivalence.md").read_text()
    assert "| mi | completion time (s) |" in table and "Agreement (p > 0.05" in table


def test_both_engines_drive_each_trial_alike(equivalence):
    _, rows, _ = equivalence
    for key, ros in rows["ros"].items():
        lockstep = rows["lockstep"][key]
        assert ros["complete"] and not ros["timed_out"], (key, ros)
        assert ros["waypoints_visited"] == lockstep["waypoints_visited"] == 1, key
        # One ROS trial of a seed varies by a few percent from run to run (its nodes'
        # timing; 34.5-36.1 s against lockstep's 34.6-34.7 s in five runs): a quarter
        # apart is an engine that drives differently, or a trial that lost its robot.
        assert lockstep["completion_time_s"] == pytest.approx(
            ros["completion_time_s"], rel=0.25), (key, ros, lockstep)
