"""A trial's schedule and waypoints (caa_mi_experiment.trial), its config files, and the recorder's
topic list and command line (caa_mi_experiment.recorder). No ROS master."""
import dataclasses
import math
import os

import pytest
import yaml
from yaml_defaults import check_documented

from caa_mi_experiment.director import DirectorParameters
from caa_mi_experiment.recorder import main as recorder_main
from caa_mi_experiment.recorder import record_command, recorded_topics
from caa_mi_experiment.trial import (ScheduleParameters, TrialSchedule, WaypointsError,
                                     WaypointTracker, area_entered, draw_schedule,
                                     read_waypoints)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXPERIMENT_CONFIG = os.path.join(ROOT, "src", "caa_mi_experiment", "config")
SIM_CONFIG = os.path.join(ROOT, "src", "caa_mi_sim", "config")
ROUNDING = 1e-3 + 1e-9  # the schedule's times are rounded to ms


def config(name, folder=EXPERIMENT_CONFIG):
    with open(os.path.join(folder, name), encoding="utf-8") as stream:
        return yaml.safe_load(stream)


# --- the schedule ------------------------------------------------------------------------------

def test_draw_schedule_is_repeatable_per_seed():
    assert draw_schedule(7) == draw_schedule(7)
    assert draw_schedule(7, ScheduleParameters()) == draw_schedule(7)
    assert draw_schedule(7).seed == 7


def test_draw_schedule_differs_across_seeds():
    schedules = [draw_schedule(seed) for seed in range(1, 21)]
    assert len({s.secondary_start for s in schedules}) == 20
    assert len({s.noise_starts[0] - s.secondary_start for s in schedules}) > 10


def schedules(parameters=None, seeds=range(1, 201)):
    return [draw_schedule(seed, parameters) for seed in seeds]


def test_the_schedule_lies_inside_its_ranges():
    p = ScheduleParameters()
    drawn = schedules()
    for s in drawn:
        assert p.secondary_earliest <= s.secondary_start <= p.secondary_latest, s
        offset = s.noise_starts[0] - s.secondary_start
        assert p.noise_offset_min - ROUNDING <= offset <= p.noise_offset_max + ROUNDING, s
        # The noise period ends inside the secondary window.
        assert s.noise_starts[0] + s.noise_period <= s.secondary_start + s.secondary_duration, s
        assert s.secondary_duration == p.secondary_duration
        assert s.noise_period == p.noise_period
    # Spread over the ranges, not bunched at one end.
    starts = [s.secondary_start for s in drawn]
    assert min(starts) < p.secondary_earliest + 10 and max(starts) > p.secondary_latest - 10
    offsets = [s.noise_starts[0] - s.secondary_start for s in drawn]
    assert min(offsets) < p.noise_offset_min + 1.5 and max(offsets) > p.noise_offset_max - 1.5


def test_the_noise_ends_inside_a_window_just_long_enough():
    p = ScheduleParameters(secondary_duration=20.0, noise_period=15.0, noise_offset_min=1.0,
                           noise_offset_max=12.0)
    for s in schedules(p):
        offset = s.noise_starts[0] - s.secondary_start
        assert 1.0 - ROUNDING <= offset <= 5.0 + ROUNDING
        assert s.noise_starts[0] + s.noise_period <= s.secondary_start + 20.0 + ROUNDING


@pytest.mark.parametrize("duration,offset_min,offset_max", [(10.0, 3.0, 12.0),
                                                            (10.0, 3.0, 8.0),
                                                            (5.0, 4.0, 4.5)])
def test_a_window_shorter_than_the_noise_still_has_the_noise_start_inside_it(
        duration, offset_min, offset_max):
    p = ScheduleParameters(secondary_duration=duration, noise_period=15.0,
                           noise_offset_min=offset_min, noise_offset_max=offset_max)
    for s in schedules(p):
        assert s.secondary_start <= s.noise_starts[0] < s.secondary_start + duration, s
        # As early as it may: it cannot end inside the window, so it overlaps it the most.
        assert s.noise_starts[0] - s.secondary_start == pytest.approx(offset_min, abs=ROUNDING)


def test_the_schedule_yaml_round_trips():
    s = draw_schedule(42)
    data = yaml.safe_load(s.to_yaml())
    assert data == dataclasses.asdict(s)
    assert TrialSchedule(**data) == s


@pytest.mark.parametrize("overrides,named", [
    ({"secondary_duration": 0.0}, "secondary_duration"),
    ({"secondary_duration": -5.0}, "secondary_duration"),
    ({"secondary_duration": math.nan}, "secondary_duration"),
    ({"noise_period": 0.0}, "noise_period"),
    ({"noise_period": math.inf}, "noise_period"),
    ({"secondary_earliest": -1.0}, "secondary_earliest"),
    ({"secondary_earliest": 120.0}, "secondary_latest"),
    ({"secondary_latest": math.inf}, "secondary_latest"),
    ({"secondary_latest": math.nan}, "secondary_latest"),
    ({"noise_offset_min": -1.0}, "noise_offset_min"),
    ({"noise_offset_min": 13.0}, "noise_offset_max"),
    ({"noise_offset_max": math.inf}, "noise_offset_max"),
    ({"noise_offset_min": 60.0, "noise_offset_max": 70.0}, "secondary_duration"),
    ({"noise_offset_min": math.nan}, "noise_offset_min"),
])
def test_schedule_parameters_reject_bad_values_by_name(overrides, named):
    p = ScheduleParameters(**overrides)
    with pytest.raises(ValueError, match=named):
        p.validate()
    with pytest.raises(ValueError, match=named):
        draw_schedule(1, p)


def test_the_default_schedule_parameters_are_valid():
    p = ScheduleParameters()
    assert p.validate() is p
    ScheduleParameters(secondary_earliest=0.0, secondary_latest=0.0, noise_offset_min=0.0,
                       noise_offset_max=0.0).validate()


# --- the protocol variants: noise windows and their overlap with the secondary task ------------

ROUTE = [("A", 0.0, 0.0), ("B", 20.0, 0.0), ("C", 20.0, 20.0), ("D", 0.0, 20.0)]


def _inside(s, start):
    """s of the window starting at ``start`` that lies inside the secondary task."""
    task_end = s.secondary_start + s.secondary_duration
    return max(0.0, min(start + s.noise_period, task_end) - max(start, s.secondary_start))


def _apart(starts, period):
    ordered = sorted(starts)
    return all(b - a >= period - ROUNDING for a, b in zip(ordered, ordered[1:]))


@pytest.mark.parametrize("windows", [1, 2, 3])
def test_nested_windows_lie_inside_the_secondary_task_one_per_slot(windows):
    p = ScheduleParameters(noise_windows=windows, overlap="nested")
    for seed in range(200):
        s = draw_schedule(seed, p)
        assert s.noise_windows == windows == len(s.noise_starts) and s.overlap == "nested"
        assert all(_inside(s, t) >= s.noise_period - ROUNDING for t in s.noise_starts), s
        assert _apart(s.noise_starts, s.noise_period), s


@pytest.mark.parametrize("windows", [1, 2])
def test_partial_windows_lie_half_in_and_half_out_across_each_end(windows):
    p = ScheduleParameters(noise_windows=windows, overlap="partial")
    shares = []
    for seed in range(200):
        s = draw_schedule(seed, p)
        assert s.noise_windows == windows
        across_end, *across_start = s.noise_starts
        assert across_end < s.secondary_start + s.secondary_duration < across_end + 15.0
        for start in across_start:
            assert start < s.secondary_start < start + 15.0
        shares += [_inside(s, t) / s.noise_period for t in s.noise_starts]
    assert 0.25 - ROUNDING <= min(shares) and max(shares) <= 0.75 + ROUNDING
    assert max(shares) - min(shares) > 0.4  # drawn over the range, not fixed


def test_independent_windows_fall_anywhere_in_the_span_whatever_the_secondary_task():
    p = ScheduleParameters(noise_windows=3, overlap="independent")
    inside_shares = []
    for seed in range(300):
        s = draw_schedule(seed, p)
        assert s.noise_windows == 3 and _apart(s.noise_starts, s.noise_period), s
        assert p.secondary_earliest - ROUNDING <= min(s.noise_starts)
        assert max(s.noise_starts) + s.noise_period <= (
            p.secondary_latest + p.secondary_duration + ROUNDING)
        inside_shares += [_inside(s, t) / s.noise_period for t in s.noise_starts]
    # At random: some windows wholly inside the task, some wholly outside, some across.
    assert min(inside_shares) == 0.0 and max(inside_shares) == pytest.approx(1.0)
    assert any(0.1 < share < 0.9 for share in inside_shares)


def test_area_windows_are_regions_on_distinct_legs_of_the_route():
    p = ScheduleParameters(noise_windows=2, overlap="area")
    legs_used = set()
    for seed in range(100):
        s = draw_schedule(seed, p, ROUTE)
        assert s.noise_starts == [] and s.noise_windows == 2
        legs = []
        for x, y, end_x, end_y in s.noise_areas:
            # Each region begins on a leg, 30-70% along it, and names the leg's end.
            leg = [i for i, (_, (_, x1, y1)) in enumerate(zip(ROUTE, ROUTE[1:]))
                   if (x1, y1) == (end_x, end_y)]
            assert len(leg) == 1, (end_x, end_y)
            (_, x0, y0), (_, x1, y1) = ROUTE[leg[0]], ROUTE[leg[0] + 1]
            along = math.hypot(x - x0, y - y0) / math.hypot(x1 - x0, y1 - y0)
            assert 0.3 - ROUNDING <= along <= 0.7 + ROUNDING
            assert math.hypot(x1 - x, y1 - y) == pytest.approx((1 - along) * math.hypot(
                x1 - x0, y1 - y0), abs=ROUNDING)  # on the leg's line
            legs.append(leg[0])
        assert len(set(legs)) == 2 and legs == sorted(legs)
        legs_used.update(legs)
    assert legs_used == {0, 1, 2}


def test_an_area_region_is_the_side_of_the_line_across_its_leg_beyond_its_point():
    area = [10.0, 0.0, 20.0, 0.0]   # on the leg from (0, 0) to (20, 0)
    heading = (20.0, 0.0)
    assert not area_entered(area, 9.9, 0.0, heading)
    assert area_entered(area, 10.0, 0.0, heading)
    assert area_entered(area, 10.5, -4.0, heading)   # however far to one side
    assert not area_entered(area, 12.0, 0.0, (20.0, 20.0))   # on another leg
    assert not area_entered(area, 12.0, 0.0, None)   # every waypoint visited


def test_one_nested_window_draws_the_schedule_it_always_drew():
    # Seed 1001 as drawn before windows were counted: the fitted population's trials keep it.
    s = draw_schedule(1001)
    assert (s.secondary_start, s.noise_starts) == (90.408, [97.994])


@pytest.mark.parametrize("overrides, message", [
    ({"noise_windows": 0}, "noise_windows = 0"), ({"noise_windows": 1.5}, "noise_windows"),
    ({"overlap": "sideways"}, "overlap = 'sideways' is not one of"),
    ({"noise_windows": 4, "overlap": "nested"}, "do not fit in the secondary task"),
    ({"noise_windows": 3, "overlap": "partial"}, "must be 1 or 2"),
    ({"noise_period": 90.0, "overlap": "partial"}, "would fill it"),
    ({"noise_windows": 12, "overlap": "independent"}, "do not fit in the 135 s")])
def test_protocol_variants_that_cannot_be_laid_out_are_refused_by_name(overrides, message):
    with pytest.raises(ValueError, match=message):
        draw_schedule(1, ScheduleParameters(**overrides), ROUTE)


def test_an_area_trial_needs_a_leg_per_window():
    with pytest.raises(ValueError, match="4 noise windows need as many legs"):
        draw_schedule(1, ScheduleParameters(noise_windows=4, overlap="area"), ROUTE)


def test_an_older_schedule_with_one_noise_start_reads_as_one_nested_window():
    s = TrialSchedule.from_yaml("secondary_start: 40\nsecondary_duration: 60\n"
                                "noise_start: 45\nnoise_period: 15\nseed: 3\n")
    assert (s.noise_starts, s.overlap, s.noise_windows) == ([45.0], "nested", 1)
    area = draw_schedule(5, ScheduleParameters(noise_windows=2, overlap="area"), ROUTE)
    assert TrialSchedule.from_yaml(area.to_yaml()) == area


# --- the waypoints -----------------------------------------------------------------------------

WAYPOINTS = [("A", 0.0, 0.0), ("B", 10.0, 0.0), ("C", 10.0, 10.0)]


def test_only_the_next_waypoint_counts():
    tracker = WaypointTracker(WAYPOINTS[1:] + WAYPOINTS[:1], 1.0)  # B, C, A
    assert tracker.next_waypoint == ("B", 10.0, 0.0)
    assert tracker.update(0.0, 0.0, 1.0) is None        # at A: not yet
    assert tracker.update(10.0, 10.0, 2.0) is None      # at C: not yet either
    assert tracker.visited == []
    assert tracker.update(10.5, 0.5, 3.0) == "B"
    assert tracker.update(10.5, 0.5, 3.5) is None       # counted once
    assert tracker.next_waypoint == ("C", 10.0, 10.0)
    assert tracker.update(10.0, 9.2, 4.0) == "C"
    assert not tracker.done
    assert tracker.update(0.3, -0.3, 5.0) == "A"
    assert tracker.visited == [("B", 3.0), ("C", 4.0), ("A", 5.0)]
    assert tracker.done and tracker.next_waypoint is None
    assert tracker.update(10.0, 0.0, 6.0) is None       # done: nothing more counts


def test_the_radius_is_inclusive():
    tracker = WaypointTracker(WAYPOINTS, 1.0)
    tracker.update(0.0, 0.0, 0.0)
    assert tracker.update(10.0, -1.0001, 1.0) is None
    assert tracker.update(10.0, -1.0, 2.0) == "B"


def test_near_any_is_any_waypoint_visited_or_not():
    tracker = WaypointTracker(WAYPOINTS, 1.5)
    assert tracker.near_any(10.0, 11.0)                 # C, not next
    assert tracker.near_any(1.0, 1.0)                   # A
    assert not tracker.near_any(5.0, 5.0)
    assert not tracker.near_any(10.0, 1.6)
    tracker.update(0.0, 0.0, 0.0)
    assert tracker.near_any(0.5, 0.0)                   # visited still counts as near


def test_no_waypoints_is_done_at_once():
    tracker = WaypointTracker([], 1.0)
    assert tracker.done and tracker.next_waypoint is None
    assert tracker.update(0.0, 0.0, 0.0) is None
    assert not tracker.near_any(0.0, 0.0)


@pytest.mark.parametrize("radius", [0.0, -1.0, math.nan])
def test_the_radius_must_be_positive(radius):
    with pytest.raises(ValueError, match="radius"):
        WaypointTracker(WAYPOINTS, radius)


# --- the config files --------------------------------------------------------------------------

def test_director_yaml_equals_code_defaults():
    defaults = {}
    for cls in (DirectorParameters, ScheduleParameters):
        defaults.update({f.name: f.default for f in dataclasses.fields(cls)})
        cls().validate()
    check_documented(config("director.yaml"), defaults)


def test_simulated_operator_yaml_equals_code_defaults():
    from caa_mi_sim.operator_station import SimulatedOperatorParameters as cls
    cls().validate()
    check_documented(config("simulated_operator.yaml", SIM_CONFIG),
           {f.name: f.default for f in dataclasses.fields(cls)})


# --- the recorder ------------------------------------------------------------------------------

def test_recorded_topics_come_from_record_yaml():
    documented = config("record.yaml")
    topics, compression = recorded_topics()
    assert topics == documented["topics"]
    assert compression == "lz4"
    for needed in ("trial/info", "trial/events", "loa_state", "cmd_vel", "scan_with_noise",
                   "head_pose", "secondary_task/answer", "ground_truth", "tf", "/clock"):
        assert needed in topics
    assert len(set(topics)) == len(topics)


def test_camera_topics_only_when_asked():
    documented = config("record.yaml")
    without, _ = recorded_topics(camera=False)
    with_camera, _ = recorded_topics(camera=True)
    assert documented["camera_topics"]
    assert not set(documented["camera_topics"]) & set(without)
    assert with_camera == without + documented["camera_topics"]


@pytest.mark.parametrize("camera", [False, True])
def test_no_face_image_is_ever_recorded(camera):
    topics, _ = recorded_topics(camera=camera)
    for topic in topics:
        name = topic.lstrip("/")
        assert not name.startswith("operator_camera"), topic
        assert "face" not in name, topic
        if "image" in name:
            assert name.startswith("camera/"), topic  # the robot's camera only


@pytest.mark.parametrize("text", [
    "topics: scan\n",
    "topics: [scan, 3]\n",
    "topics: [scan, '']\n",
    "compression: lz4\n",
    "- scan\n- odom\n",
    "",
    "topics: [scan\n",
])
def test_a_malformed_topic_file_is_a_value_error_naming_it(tmp_path, text):
    path = tmp_path / "my_topics.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match="my_topics.yaml"):
        recorded_topics(str(path))


def test_a_missing_topic_file_is_a_value_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match="absent.yaml"):
        recorded_topics(str(tmp_path / "absent.yaml"))


def test_a_topic_file_of_its_own(tmp_path):
    path = tmp_path / "topics.yaml"
    path.write_text("topics: [scan, odom]\ncamera_topics: [camera/image_raw]\n"
                    "compression: bz2\n")
    assert recorded_topics(str(path)) == (["scan", "odom"], "bz2")
    assert recorded_topics(str(path), camera=True) == (["scan", "odom", "camera/image_raw"],
                                                       "bz2")
    path.write_text("topics: [scan]\n")
    assert recorded_topics(str(path), camera=True) == (["scan"], "lz4")


@pytest.mark.parametrize("extra", ["camera/image_raw", "null", "[camera/image_raw, 5]"])
def test_malformed_camera_topics_are_a_value_error_naming_the_file(tmp_path, extra):
    path = tmp_path / "cam_topics.yaml"
    path.write_text("topics: [scan]\ncamera_topics: %s\n" % extra)
    with pytest.raises(ValueError, match="cam_topics.yaml"):
        recorded_topics(str(path), camera=True)


@pytest.mark.parametrize("value", ["gzip", "null", "5"])
def test_an_unknown_compression_is_a_value_error_naming_the_file(tmp_path, value):
    path = tmp_path / "zip_topics.yaml"
    path.write_text("topics: [scan]\ncompression: %s\n" % value)
    with pytest.raises(ValueError, match="zip_topics.yaml"):
        recorded_topics(str(path))


def test_an_empty_topic_list_is_refused(tmp_path):
    path = tmp_path / "empty_topics.yaml"
    path.write_text("topics: []\n")
    with pytest.raises(ValueError, match="empty_topics.yaml.*empty"):
        recorded_topics(str(path))


def test_record_command():
    # rosbag's recorder itself: the `rosbag record` front end has no --min-space (its 1 GB
    # default refuses many disks) and exits 0 when recording fails.
    record = ["rosrun", "rosbag", "record"]
    assert record_command("/bags/t.bag", ["scan", "odom"], "lz4", ["__name:=rec"]) == record + [
        "-O", "/bags/t.bag", "--min-space", "10M", "--lz4", "scan", "odom", "__name:=rec"]
    assert record_command("t.bag", ["scan"]) == record + ["-O", "t.bag", "--min-space", "10M",
                                                          "--lz4", "scan"]
    assert record_command("t.bag", ("scan",), "bz2", min_space_mb=20) == record + [
        "-O", "t.bag", "--min-space", "20M", "--bz2", "scan"]
    assert record_command("t.bag", ["scan"], "none") == record + ["-O", "t.bag",
                                                                  "--min-space", "10M", "scan"]


def test_record_command_of_the_record_file():
    topics, compression = recorded_topics()
    command = record_command("trial.bag", topics, compression, ("__log:=x",))
    assert command[:8] == ["rosrun", "rosbag", "record", "-O", "trial.bag", "--min-space",
                           "10M", "--lz4"]
    assert command[8:-1] == topics and command[-1] == "__log:=x"


def test_the_recorder_reports_a_malformed_topic_file(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("topics: scan\n")
    code = recorder_main(["--bag", str(tmp_path / "t.bag"), "--topics", str(path),
                          "__name:=trial_recorder"])
    assert code == 2
    assert "broken.yaml" in capsys.readouterr().err
    assert not (tmp_path / "t.bag").exists()


# A stand-in for rosbag's recorder: argv[1] says what it does, argv[2] is written once it
# runs; on SIGINT it closes (exits 0), as rosbag does.
FAKE_RECORD = r'''
import signal, sys, time
stop = []
signal.signal(signal.SIGINT, lambda *_: stop.append(1))
open(sys.argv[2], "w").close()
if sys.argv[1] == "disk_check":
    print("\x1b[31m[ERROR] [1.5]: Less than 10M of space free on disk with /x/t.bag.active. "
          "Disabling recording.\x1b[0m", file=sys.stderr, flush=True)
    sys.exit(1)
if sys.argv[1] == "exits":
    sys.exit(1)
if sys.argv[1] == "warns":
    print("[ WARN] [1.5]: Less than 5 x 10M of space free on disk with '/x/t.bag.active'.",
          file=sys.stderr, flush=True)
deadline = time.monotonic() + 30
while not stop and time.monotonic() < deadline:
    time.sleep(0.02)
sys.exit(0 if stop else 9)
'''


def _fake_record(tmp_path, mode):
    import sys
    script = tmp_path / "record.py"
    script.write_text(FAKE_RECORD)
    return [sys.executable, str(script), mode, str(tmp_path / "running")]


def _when_running(tmp_path, action):
    import threading
    import time

    def wait_then_act():
        deadline = time.monotonic() + 20
        while not (tmp_path / "running").exists() and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(0.2)
        action()
    threading.Thread(target=wait_then_act, daemon=True).start()


def test_the_recorder_passes_the_stop_on_to_rosbag_and_exits_0(tmp_path, capsys):
    import signal

    from caa_mi_experiment import recorder
    _when_running(tmp_path, lambda: os.kill(os.getpid(), signal.SIGINT))  # roslaunch's stop
    # rosbag's warning below 5 x --min-space goes through, and recording goes on.
    assert recorder.supervise(_fake_record(tmp_path, "warns"), str(tmp_path / "t.bag")) == 0
    err = capsys.readouterr().err
    assert "Less than 5 x 10M" in err and "error" not in err


def test_rosbag_disabling_recording_for_lack_of_space_is_a_full_disk(tmp_path, capsys):
    # What rosbag record does below its --min-space: it logs this, closes the bag, exits.
    from caa_mi_experiment import recorder
    assert recorder.supervise(_fake_record(tmp_path, "disk_check"), str(tmp_path / "t.bag")) == 3
    err = capsys.readouterr().err
    line = [l for l in err.splitlines() if l.startswith("trial_recorder: error:")]
    assert len(line) == 1, err
    assert line[0].startswith("trial_recorder: error: the disk is full: ")
    assert "MB free in %s (the disk mounted at " % tmp_path in line[0]
    assert "its bag is closed" in line[0]
    assert line[0].endswith("rosbag: [ERROR] [1.5]: Less than 10M of space free on disk with "
                            "/x/t.bag.active. Disabling recording.")


def test_rosbag_ending_on_its_own_is_an_error_naming_its_status(tmp_path, capsys):
    from caa_mi_experiment import recorder
    (tmp_path / "t.bag.active").write_bytes(b"")  # as rosbag leaves a bag it did not close
    assert recorder.supervise(_fake_record(tmp_path, "exits"), str(tmp_path / "t.bag")) == 1
    assert ("trial_recorder: error: rosbag stopped recording 0 s in (exit status 1) and its "
            "bag is left unindexed (%s.active)" % (tmp_path / "t.bag")) in capsys.readouterr().err


def test_a_disk_filling_up_stops_the_recording_while_the_bag_can_be_closed(tmp_path, capsys,
                                                                          monkeypatch):
    from caa_mi_experiment import recorder
    free = [500.0]
    monkeypatch.setattr(recorder, "free_mb", lambda path: free[0])
    _when_running(tmp_path, lambda: free.__setitem__(0, 7.5))
    # The stand-in exits 0 only on SIGINT: the recorder stopped it, as roslaunch would.
    assert recorder.supervise(_fake_record(tmp_path, "records"), str(tmp_path / "t.bag")) == 3
    err = capsys.readouterr().err
    assert "trial_recorder: error: the disk is full: 7.5 MB free in %s" % tmp_path in err
    assert "its bag is closed" in err


def test_the_recorder_refuses_to_start_on_a_nearly_full_disk(tmp_path, capsys, monkeypatch):
    from caa_mi_experiment import recorder
    monkeypatch.setattr(recorder, "free_mb", lambda path: 42.0)
    monkeypatch.setattr(recorder.shutil, "which", lambda name: "/usr/bin/" + name)
    started = []
    monkeypatch.setattr(recorder, "supervise", lambda *a: started.append(a) or 0)
    assert recorder_main(["--bag", str(tmp_path / "t.bag"), "__name:=trial_recorder"]) == 3
    assert not started
    err = capsys.readouterr().err.strip()
    assert err == ("trial_recorder: error: the disk is full: 42.0 MB free in %s (the disk "
                   "mounted at %s); a trial needs at least 100 MB (--min-free): free space "
                   "or record elsewhere" % (tmp_path, recorder.mount_point(str(tmp_path))))
    assert recorder_main(["--bag", str(tmp_path / "t.bag"), "--min-free", "40"]) == 0
    assert started  # 42 MB is enough for a minimum of 40


def test_the_launch_files_pass_the_recorders_free_space_default():
    import xml.etree.ElementTree as ET

    from caa_mi_experiment.recorder import MIN_FREE_MB
    # Every launch file that offers record_min_free defaults it to the recorder's minimum
    # (test_launch_defaults checks that the includes pass it on).
    offering = [name for name in sorted(os.listdir(os.path.join(ROOT, "launch")))
                if ET.parse(os.path.join(ROOT, "launch", name)).getroot()
                .find("arg[@name='record_min_free']") is not None]
    assert {"protocol.launch", "trial.launch", "sim_baseline.launch"} <= set(offering)
    for name in offering:
        arg = ET.parse(os.path.join(ROOT, "launch", name)).getroot() \
            .find("arg[@name='record_min_free']")
        assert float(arg.get("default")) == MIN_FREE_MB, name
    node = ET.parse(os.path.join(ROOT, "launch", "protocol.launch")).getroot() \
        .find("node[@name='trial_recorder']")
    assert "--min-free $(arg record_min_free)" in node.get("args")
    assert node.get("required") == "true"  # a stopped recording ends the trial


def test_read_waypoints_of_a_world_file_in_order():
    from caa_mi_sim.world import default_world_path, load_world
    world = load_world(default_world_path())
    assert read_waypoints(default_world_path()) == [(w.name, *w.position)
                                                   for w in world.waypoints]


def test_read_waypoints_of_a_site_file(tmp_path):
    site = tmp_path / "site.yaml"
    site.write_text("waypoints:\n  - {name: door, position: [1.5, -2]}\n"
                    "  - {name: desk, position: [4, 0.25]}\n")
    assert read_waypoints(str(site)) == [("door", 1.5, -2.0), ("desk", 4.0, 0.25)]


@pytest.mark.parametrize("text, message", [
    ("waypoints:\n  - {name: A, position: [.nan, 0]}\n", "is not finite"),
    ("waypoints:\n  - {name: A, position: [0]}\n", "expected 2 numbers"),
    ("waypoints:\n  - {name: A, position: [0, 0]}\n  - {name: A, position: [1, 1]}\n",
     "waypoint A is defined twice"),
    ("waypoints: {A: [0, 0]}\n", "expected a list"),
    ("waypoints:\n  - [0, 0]\n", "expected a mapping with a name"),
    ("- just a list\n", "expected a mapping with a waypoints list"),
    ("waypoints: [\n", "not valid YAML"),
])
def test_read_waypoints_names_what_is_wrong(tmp_path, text, message):
    site = tmp_path / "site.yaml"
    site.write_text(text)
    with pytest.raises(WaypointsError, match=message):
        read_waypoints(str(site))


def test_read_waypoints_of_a_missing_file(tmp_path):
    with pytest.raises(WaypointsError, match="No such file"):
        read_waypoints(str(tmp_path / "none.yaml"))


def test_a_schedule_round_trips_through_its_yaml():
    schedule = draw_schedule(7)
    assert TrialSchedule.from_yaml(schedule.to_yaml()) == schedule


@pytest.mark.parametrize("text, message", [
    ("secondary_start: .nan\nsecondary_duration: 60\nnoise_start: 50\nnoise_period: 15\n",
     "secondary_start = nan must be a number"),
    ("secondary_start: 40\nsecondary_duration: true\nnoise_start: 50\nnoise_period: 15\n",
     "secondary_duration = True"),
    ("secondary_start: 40\nsecondary_duration: 60\nnoise_start: 50\n", "noise_period = None"),
    ("[40, 60]\n", "must be a mapping"),
    ("secondary_start: [\n", "not YAML"),
    ("secondary_start: 40\nsecondary_duration: 60\nnoise_starts: 50\nnoise_period: 15\n",
     "noise_starts = 50 must be a list"),
    ("secondary_start: 40\nsecondary_duration: 60\nnoise_starts: [50]\nnoise_period: 15\n"
     "overlap: diagonal\n", "overlap = 'diagonal'"),
    ("secondary_start: 40\nsecondary_duration: 60\nnoise_period: 15\noverlap: area\n"
     "noise_areas: [[1, 2, 3]]\n", "list of \\[x, y, end_x, end_y\\]"),
])
def test_a_bad_schedule_yaml_names_what_is_wrong(text, message):
    with pytest.raises(ValueError, match=message):
        TrialSchedule.from_yaml(text)
