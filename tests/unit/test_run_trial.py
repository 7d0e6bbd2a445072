"""run_trial's reading of a failed launch (launch.log) and its free-space check. No ROS
master: the launch.log lines are as roslaunch, rospy and the recorder write them."""
import pytest

from caa_mi_experiment import recorder
from caa_mi_sim import run_trial as rt

RED, PLAIN = "\x1b[31m", "\x1b[0m"
STARTED = ("$ roslaunch -p 40000 --screen /ws/launch/trial.launch operator:=simulated\n"
           "[INFO] [1.0, 0.0]: /trial_director: participant 1, controller mi, seed 1\n")
DIRECTOR_DIED = (
    RED + "=" * 80 + "REQUIRED process [trial_director-13] has died!\n"
    "process has died [pid 30801, exit code 2, cmd /ws/devel/lib/caa_mi_experiment/trial_director "
    "__name:=trial_director __log:=/x/trial_director-13.log].\n"
    "log file: /x/trial_director-13*.log\nInitiating shutdown!\n" + "=" * 80 + PLAIN + "\n")


def _failure(tmp_path, text):
    path = tmp_path / "launch.log"
    path.write_text(text)
    return rt.launch_failure(str(path))


def test_a_nodes_fatal_line_is_the_reason_and_a_bad_configuration(tmp_path):
    fatal = ("[FATAL] [1797544518.273167, 0.000000]: /trial_director: parameter "
             "~waypoint_count = 99 but the world has 6 waypoints\n")
    failure = _failure(tmp_path, STARTED + RED + fatal + PLAIN + fatal + DIRECTOR_DIED)
    assert failure == (2, "/trial_director: parameter ~waypoint_count = 99 but the world has "
                          "6 waypoints", False)


def test_without_a_fatal_line_the_required_node_that_died_is_named(tmp_path):
    assert _failure(tmp_path, STARTED + DIRECTOR_DIED) == (
        1, "the required node trial_director died (exit code 2)", False)


def test_the_recorders_error_comes_first_and_a_full_disk_exits_3(tmp_path):
    line = ("the disk is full: 4.8 MB free in /t (the disk mounted at /t); the recording "
            "stopped 17 s in and its bag is closed: free space, or record elsewhere, and run "
            "the trial again")
    died = DIRECTOR_DIED.replace("trial_director-13", "trial_recorder-14")
    fatal = "[FATAL] [2.0, 1.0]: /mixer: shutting down\n"
    assert _failure(tmp_path, STARTED + fatal + recorder.ERROR_PREFIX + line + "\n" + died) \
        == (3, line, True)
    other = "rosbag stopped recording 40 s in (exit status 1)"
    assert _failure(tmp_path, STARTED + recorder.ERROR_PREFIX + other + "\n") == (1, other, True)


def test_a_clean_or_missing_log_shows_no_failure(tmp_path):
    assert _failure(tmp_path, STARTED) is None
    assert rt.launch_failure(str(tmp_path / "absent.log")) is None


def test_run_trial_refuses_a_nearly_full_disk_before_it_touches_anything(tmp_path, capsys,
                                                                        monkeypatch):
    monkeypatch.setattr(recorder, "free_mb", lambda path: 12.5)
    (tmp_path / "trial.bag").write_bytes(b"an earlier trial")
    assert rt.main(["--out", str(tmp_path), "--quiet"]) == 3
    assert capsys.readouterr().err == (
        "run_trial: error: the disk is full: 12.5 MB free in %s (the disk mounted at %s); a "
        "trial needs at least 100 MB (--min-free): free space or record elsewhere\n"
        % (tmp_path, recorder.mount_point(str(tmp_path))))
    assert (tmp_path / "trial.bag").read_bytes() == b"an earlier trial"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.bag"]


def test_min_free_must_leave_room_above_the_stop(capsys):
    with pytest.raises(SystemExit):
        rt.parse_args(["--min-free", "5"])
    assert "--min-free must be > 10" in capsys.readouterr().err
    assert rt.parse_args([]).min_free == recorder.MIN_FREE_MB


@pytest.mark.parametrize("argv, message", [
    (["--noise-windows", "5"], "overlap nested: 5 windows of 15 s do not fit"),
    (["--overlap", "partial", "--noise-windows", "3"], "must be 1 or 2, not 3"),
    (["--overlap", "area", "--noise-windows", "3", "--waypoints", "3"],
     "3 noise windows need as many legs between waypoints, the route has 2"),
    (["--noise-windows", "1", "--waypoints", "99"], "--waypoints 99: the arena has 6 waypoints")])
def test_a_protocol_the_director_would_refuse_is_refused_before_the_trial(argv, message,
                                                                           capsys):
    with pytest.raises(SystemExit) as exit_:
        rt.parse_args(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "the protocol cannot be laid out: " in err and message in err
    assert rt.parse_args(argv[:2] + ["--noise-windows", "1"]).noise_windows == 1


def test_a_baseline_runs_at_the_trials_real_time_factor():
    """The operator answers the baseline's questions under the trials' conditions."""
    trial, baseline = rt.parse_args([]), rt.parse_args(["--baseline"])
    assert baseline.real_time_factor == trial.real_time_factor == rt.REAL_TIME_FACTOR
    assert rt.parse_args(["--gui"]).real_time_factor == rt.GUI_REAL_TIME_FACTOR
    assert rt.parse_args(["--baseline", "--real-time-factor", "12"]).real_time_factor == 12.0
