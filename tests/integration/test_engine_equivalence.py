"""The small version of bench_equivalence: two participants' short trials of both controllers
on both engines (run_experiment with --jobs 2 on each), compared. Too few trials for the
permutation test to mean much, so it checks what must hold trial by trial: every trial of
both engines completes, visits the same waypoints, and takes about as long on each engine,
and the comparison is written. About 3 minutes on 2 cores."""
import json
import subprocess

import pytest

from caa_mi.own_master import ros_environment
from caa_mi_experiment.analysis.rows import read_trials_csv

from processes import workspace_ready

TIMEOUT_S = 1500


def test_both_engines_run_the_same_short_experiment_alike(tmp_path):
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    out = tmp_path / "equivalence"
    figures = tmp_path / "figures.json"
    command = ["rosrun", "caa_mi_sim", "bench_equivalence", "--participants", "2",
               "--waypoints", "1", "--timeout", "240", "--jobs", "2", "--out", str(out),
               "--json", str(figures)]
    proc = subprocess.run(command, env=ros_environment(str(tmp_path / "ros")),
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-6000:]
    rows = {engine: {(r["participant"], r["controller"]): r
                     for r in read_trials_csv(str(out / engine / "trials.csv"))}
            for engine in ("ros", "lockstep")}
    assert sorted(rows["ros"]) == sorted(rows["lockstep"]) == [
        ("1", "caa_mi"), ("1", "mi"), ("2", "caa_mi"), ("2", "mi")]
    for key, ros in rows["ros"].items():
        lockstep = rows["lockstep"][key]
        assert ros["complete"] and lockstep["complete"] and not ros["timed_out"] \
            and not lockstep["timed_out"], key
        assert ros["waypoints_visited"] == lockstep["waypoints_visited"] == 1, key
        # One ROS trial of a seed varies by up to about 10% from run to run (its nodes'
        # timing): a quarter apart is an engine that drives differently, not chance.
        assert lockstep["completion_time_s"] == pytest.approx(
            ros["completion_time_s"], rel=0.25), (key, ros, lockstep)
    recorded = json.loads(figures.read_text())
    assert recorded["compared"] == 12 and set(recorded["comparison"]) == {"mi", "caa_mi"}
    assert recorded["cost"]["lockstep"]["wall_s"] > 0 and recorded["cost"]["ros"]["cpu_s"] > 0
    table = (out / "equivalence.md").read_text()
    assert "| mi | completion time (s) |" in table and "Agreement (p > 0.05" in table
