"""run_experiment end to end: a real Dask LocalCluster of 2 workers runs two short real trials.

About 1-2 minutes on 2 idle cores (two simulations at once); it needs the built and sourced
workspace (scripts/run_tests.sh does both) and is skipped, saying why, without it.
"""
import subprocess

import pytest

from caa_mi.own_master import ros_environment

from processes import workspace_ready

# Wall seconds for the whole command: two trials of up to 120 sim s at a real-time factor
# of 3 take 1-2 minutes; the rest is slack for a loaded machine.
TIMEOUT_S = 900


def test_two_short_trials_on_a_local_cluster(tmp_path):
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    out = tmp_path / "experiment"
    env = ros_environment(str(tmp_path / "ros"))  # no master: every trial starts its own
    command = ["rosrun", "caa_mi_sim", "run_experiment", "--participants", "1",
               "--no-baseline", "--waypoints", "1", "--timeout", "240",
               "--real-time-factor", "3", "--jobs", "2", "--out", str(out)]
    proc = subprocess.run(command, env=env, capture_output=True, text=True, timeout=TIMEOUT_S)
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, "run_experiment failed:\n%s" % output[-6000:]

    from caa_mi_experiment.analysis.rows import read_trials_csv
    rows = read_trials_csv(str(out / "trials.csv"))
    assert sorted((r["participant"], r["controller"], r["order"], r["seed"]) for r in rows) == [
        ("1", "caa_mi", 2, 1001), ("1", "mi", 1, 1001)], rows
    assert all(r["complete"] is True for r in rows), rows
    assert (out / "summary.md").is_file() and (out / "summary.json").is_file()
    for controller in ("mi", "caa_mi"):
        trial = out / "trials" / ("p01_%s" % controller)
        for name in ("trial.bag", "metrics.json", "timeline.png", "participant.yaml",
                     "launch.log"):
            assert (trial / name).is_file(), "%s lacks %s" % (trial, name)
    assert not (out / ".staging").exists()
    assert "wall time" in proc.stdout

    # Resuming: both trials are finished, so nothing runs and the summary is rewritten.
    again = subprocess.run(command, env=env, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "2 finished already (skipped), 0 to run" in again.stdout
