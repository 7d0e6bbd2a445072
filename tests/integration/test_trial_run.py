"""run_trial end to end: a short real trial (two waypoints, short windows) on its own master.

Checks what a user gets: the files, a closed bag holding every recorded topic, and
metrics.json agreeing with what the bag itself says; and that Ctrl-C (SIGINT) closes the
bag and writes metrics marked incomplete.
"""
import json
import math
import os
import signal
import subprocess
import time

import pytest

from caa_mi.own_master import master_uri, processes_of_master
from caa_mi_experiment.recorder import recorded_topics

from processes import workspace_ready

SHORT = ["--waypoints", "2", "--timeout", "240", "--secondary-start", "8", "12",
         "--secondary-duration", "25", "--noise-period", "8", "--quiet"]
# Published only when something happens that a short trial need not contain: a stop, a
# switch, a goal that ends before the trial does.
EVENT_DRIVEN = {"move_base/cancel", "loa_request", "move_base/result", "expert_move_base/result"}


def _short_with_waypoints(count):
    """SHORT, visiting ``count`` waypoints."""
    args = list(SHORT)
    args[args.index("--waypoints") + 1] = str(count)
    return args


@pytest.fixture(scope="module")
def short_trial(tmp_path_factory):
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    out = tmp_path_factory.mktemp("trial")
    proc = subprocess.run(["rosrun", "caa_mi_sim", "run_trial", "--controller", "mi",
                           "--participant", "2", "--seed", "3", "--out", str(out)] + SHORT,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:] + _tail(out / "launch.log")
    return out


def _tail(path, size=4000):
    try:
        return "\n--- launch.log ---\n" + path.read_text(errors="replace")[-size:]
    except OSError:
        return ""


def _read_bag(path):
    import rosbag
    with rosbag.Bag(str(path)) as bag:
        topics = set(bag.get_type_and_topic_info().topics)
        messages = {}
        for topic, msg, _ in bag.read_messages(topics=["trial/events", "loa_state",
                                                       "collisions", "secondary_task/events",
                                                       "ground_truth"]):
            messages.setdefault(topic, []).append(msg)
    return topics, messages


def _time_in_levels(states, start, end):
    """Seconds in each level between start and end, from the LoaState messages alone."""
    times = {}
    level, since = states[0].previous_level, start
    for state in states:
        t = min(max(state.header.stamp.to_sec(), start), end)
        times[level] = times.get(level, 0.0) + t - since
        level, since = state.level, t
    times[level] = times.get(level, 0.0) + end - since
    return times


def test_the_trial_leaves_its_files_and_a_closed_bag(short_trial):
    for name in ("trial.bag", "metrics.json", "timeline.png", "participant.yaml",
                 "launch.log"):
        assert (short_trial / name).stat().st_size > 0, name
    assert not (short_trial / "trial.bag.active").exists()


def test_the_bag_holds_every_recorded_topic_and_no_camera(short_trial):
    topics, _ = _read_bag(short_trial / "trial.bag")
    wanted, _ = recorded_topics()
    missing = {t.lstrip("/") for t in wanted} - {t.lstrip("/") for t in topics} - EVENT_DRIVEN
    assert not missing, "recorded topics absent from the bag: %s" % sorted(missing)
    camera, _ = recorded_topics(camera=True)
    assert not [t for t in topics if "image" in t or "camera" in t]
    assert set(camera) - set(wanted)  # the camera is recordable, just not by default


def test_metrics_agree_with_the_bag(short_trial):
    """metrics.json against facts counted here from the bag's own messages, not by the
    metrics code."""
    metrics = json.loads((short_trial / "metrics.json").read_text())
    _, messages = _read_bag(short_trial / "trial.bag")
    events = messages["trial/events"]
    names = [e.name for e in events]
    start = next(e.header.stamp.to_sec() for e in events if e.name == "trial_start")
    end = next(e for e in events if e.name == "trial_end")
    assert metrics["outcome"] == end.detail == "completed"
    assert metrics["complete"] is True
    assert metrics["completion_time_s"] == pytest.approx(end.header.stamp.to_sec() - start,
                                                         abs=1e-3)
    assert metrics["waypoints_visited"] == names.count("waypoint_visited") == 2
    assert "laser_noise_start" in names and "secondary_task_start" in names
    switches = [m for m in messages["loa_state"] if m.level != m.previous_level]
    assert metrics["loa_switches"] == len(switches)
    assert metrics["operator_switches"] == sum(m.initiator == 1 for m in switches)
    assert metrics["ai_switches"] == sum(m.initiator == 2 for m in switches)
    assert metrics["collisions"] == messages["collisions"][-1].data
    end_time = end.header.stamp.to_sec()
    times = _time_in_levels(messages["loa_state"], start, end_time)
    assert metrics["time_teleop_s"] == pytest.approx(times.get(1, 0.0), abs=1e-3)
    assert metrics["time_autonomy_s"] == pytest.approx(times.get(2, 0.0), abs=1e-3)
    poses = [m.pose.pose.position for m in messages["ground_truth"]
             if start <= m.header.stamp.to_sec() <= end_time]
    driven = sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(poses, poses[1:]))
    assert metrics["path_length_m"] == pytest.approx(driven, rel=0.01) and driven > 5.0
    answers = [e for e in messages["secondary_task/events"] if e.type == 3]
    assert metrics["secondary_answers"] == len(answers) > 0
    assert metrics["secondary_correct"] == sum(e.correct for e in answers)
    assert len(metrics["noise_windows"]) == 1 and len(metrics["secondary_windows"]) == 1
    assert metrics["controller_tick_rate_hz"] == pytest.approx(5.0, rel=0.1)
    assert metrics["participant"] == "2" and metrics["controller"] == "mi"


def test_ctrl_c_closes_the_bag_and_marks_the_metrics_incomplete(tmp_path):
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    # Four waypoints: after A is logged, three legs remain, so the Ctrl-C lands inside the
    # trial even when a loaded machine delays the log line (two gave a race lost in CI).
    longer = _short_with_waypoints(4)
    # As from a terminal: SIGINT at its default, whatever this process inherited or set
    # (a child inherits an ignored SIGINT, and Python then never raises KeyboardInterrupt).
    proc = subprocess.Popen(["rosrun", "caa_mi_sim", "run_trial", "--out", str(tmp_path)]
                            + longer, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    log = tmp_path / "launch.log"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if log.exists() and "waypoint_visited A" in log.read_text(errors="replace"):
            break
        time.sleep(0.5)
    assert proc.poll() is None, "the trial ended before it could be interrupted"
    os.kill(proc.pid, signal.SIGINT)  # as Ctrl-C on the terminal delivers it to run_trial
    try:
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr[-2000:] + _tail(log)
    assert (tmp_path / "trial.bag").exists() and not (tmp_path / "trial.bag.active").exists()
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["outcome"] == "interrupted"
    port = log.read_text().split()[3]  # "$ roslaunch -p PORT ..."
    assert processes_of_master(master_uri(int(port))) == [], "nodes left running"
    assert metrics["waypoints_visited"] >= 1


def test_analyze_reads_the_real_bag_as_run_trial_did(short_trial, tmp_path):
    from caa_mi_experiment.analysis.rows import read_trials_csv
    from caa_mi_experiment.analyze_cli import main as analyze
    assert analyze([str(short_trial / "trial.bag"), "--out", str(tmp_path)]) == 0
    metrics = json.loads((short_trial / "metrics.json").read_text())
    rows = read_trials_csv(str(tmp_path / "trials.csv"))
    assert len(rows) == 1
    for key in ("participant", "controller", "completion_time_s", "loa_switches",
                "ai_switches_to_teleop_unavailable", "secondary_correct", "complete"):
        assert rows[0][key] == metrics[key], key
    assert "CAA-MI against MI" in (tmp_path / "summary.md").read_text()


# --- a launch that fails, a full disk ------------------------------------------------------

def _error_lines(stderr):
    return [line for line in stderr.splitlines() if line.startswith("run_trial: error:")]


@pytest.mark.parametrize("argv, fatal", [
    (["--controller", "/etc/passwd"],
     "/mi_controller: rule base /etc/passwd: expected one output variable and one rule block"),
])
def test_a_launch_that_fails_shows_the_fatal_line_and_exits_2(tmp_path, argv, fatal):
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    proc = subprocess.run(["rosrun", "caa_mi_sim", "run_trial", "--out", str(tmp_path),
                           "--quiet"] + argv, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr[-2000:] + _tail(tmp_path / "launch.log")
    lines = _error_lines(proc.stderr)
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith("run_trial: error: the launch ended before the trial started: "
                               + fatal)
    assert lines[0].endswith("; see %s" % (tmp_path / "launch.log"))


def test_a_nearly_full_disk_is_refused_before_the_trial_starts(tmp_path):
    from mounts import tmpfs
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    with tmpfs(tmp_path / "small", "3m") as disk:
        (disk / "trial").mkdir()
        (disk / "trial" / "trial.bag").write_bytes(b"an earlier trial's bag")
        proc = subprocess.run(["rosrun", "caa_mi_sim", "run_trial", "--out",
                               str(disk / "trial"), "--quiet"], capture_output=True,
                              text=True, timeout=120)
        # The recorder on its own (a human trial's launch) refuses the same way.
        recorder = subprocess.run(["rosrun", "caa_mi_experiment", "trial_recorder", "--bag",
                                   str(disk / "human" / "trial.bag")], capture_output=True,
                                  text=True, timeout=60)
        kept = (disk / "trial" / "trial.bag").read_bytes()
        launched = (disk / "trial" / "launch.log").exists()
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.strip() == (
        "run_trial: error: the disk is full: 3.0 MB free in %s (the disk mounted at %s); a "
        "trial needs at least 100 MB (--min-free): free space or record elsewhere"
        % (disk / "trial", disk))
    assert kept == b"an earlier trial's bag" and not launched
    assert recorder.returncode == 3, recorder.stderr
    assert recorder.stderr.strip().startswith(
        "trial_recorder: error: the disk is full: 3.0 MB free in %s" % (disk / "human"))


def test_a_disk_that_fills_up_ends_the_trial_at_once_with_its_bag_closed(tmp_path):
    # A disk of 48 MB, with --min-free 20 to start; once the trial runs, a file takes all
    # but 5 MB, below the 10 MB a recording keeps free.
    from mounts import tmpfs
    reason = workspace_ready()
    if reason:
        pytest.skip(reason)
    longer = _short_with_waypoints(6)
    with tmpfs(tmp_path / "disk", "48m") as disk:
        out = disk / "trial"
        log = out / "launch.log"
        proc = subprocess.Popen(["rosrun", "caa_mi_sim", "run_trial", "--out", str(out),
                                 "--min-free", "20"] + longer, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            deadline = time.monotonic() + 300
            while time.monotonic() < deadline and proc.poll() is None:
                if log.exists() and "waypoint_visited A" in log.read_text(errors="replace"):
                    break
                time.sleep(0.5)
            assert proc.poll() is None, "the trial ended before the disk filled"
            stat = os.statvfs(str(disk))
            with open(str(disk / "filler"), "wb") as stream:
                os.posix_fallocate(stream.fileno(), 0,
                                   stat.f_bavail * stat.f_frsize - 5 * 1024 * 1024)
            filled = time.monotonic()
            _, stderr = proc.communicate(timeout=120)
            took = time.monotonic() - filled
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
        text = log.read_text(errors="replace")
        bag_closed = (out / "trial.bag").exists() and not (out / "trial.bag.active").exists()
        topics, _ = _read_bag(out / "trial.bag") if bag_closed else (set(), {})
        metrics_written = (out / "metrics.json").exists()
        port = text.split()[3]
    assert proc.returncode == 3, stderr[-2000:] + text[-3000:]
    lines = _error_lines(stderr)
    assert len(lines) == 1 and lines[0].startswith(
        "run_trial: error: the trial was stopped: the disk is full: "), stderr
    assert "MB free in %s (the disk mounted at %s)" % (out, disk) in lines[0]
    assert took < 60, "the trial went on %.0f s after the disk filled" % took
    assert "waypoint_visited F" not in text  # ended at once, not at its end
    # The bag holds the trial up to the full disk.
    assert bag_closed and {"trial/info", "trial/events"} <= {t.lstrip("/") for t in topics}
    assert not metrics_written  # nothing more on a full disk; the rerun redoes the trial
    assert processes_of_master(master_uri(int(port))) == [], "nodes left running"
