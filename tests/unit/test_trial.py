"""A trial's schedule and waypoints (caa_mi_sim.trial), its config files, and the recorder's
topic list and command line (caa_mi_sim.recorder). No ROS master."""
import dataclasses
import math
import os

import pytest
import yaml
from yaml_defaults import check_documented

from caa_mi_sim.recorder import main as recorder_main, record_command, recorded_topics
from caa_mi_sim.trial import ScheduleParameters, TrialSchedule, WaypointTracker, draw_schedule

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONFIG = os.path.join(ROOT, "src", "caa_mi_sim", "config")
ROUNDING = 1e-3 + 1e-9  # the schedule's times are rounded to ms


def config(name):
    with open(os.path.join(CONFIG, name), encoding="utf-8") as stream:
        return yaml.safe_load(stream)


# --- the schedule ------------------------------------------------------------------------------

def test_draw_schedule_is_repeatable_per_seed():
    assert draw_schedule(7) == draw_schedule(7)
    assert draw_schedule(7, ScheduleParameters()) == draw_schedule(7)
    assert draw_schedule(7).seed == 7


def test_draw_schedule_differs_across_seeds():
    schedules = [draw_schedule(seed) for seed in range(1, 21)]
    assert len({s.secondary_start for s in schedules}) == 20
    assert len({s.noise_start - s.secondary_start for s in schedules}) > 10


def schedules(parameters=None, seeds=range(1, 201)):
    return [draw_schedule(seed, parameters) for seed in seeds]


def test_the_schedule_lies_inside_its_ranges():
    p = ScheduleParameters()
    drawn = schedules()
    for s in drawn:
        assert p.secondary_earliest <= s.secondary_start <= p.secondary_latest, s
        offset = s.noise_start - s.secondary_start
        assert p.noise_offset_min - ROUNDING <= offset <= p.noise_offset_max + ROUNDING, s
        # The noise period ends inside the secondary window.
        assert s.noise_start + s.noise_period <= s.secondary_start + s.secondary_duration, s
        assert s.secondary_duration == p.secondary_duration
        assert s.noise_period == p.noise_period
    # Spread over the ranges, not bunched at one end.
    starts = [s.secondary_start for s in drawn]
    assert min(starts) < p.secondary_earliest + 10 and max(starts) > p.secondary_latest - 10
    offsets = [s.noise_start - s.secondary_start for s in drawn]
    assert min(offsets) < p.noise_offset_min + 1.5 and max(offsets) > p.noise_offset_max - 1.5


def test_the_noise_ends_inside_a_window_just_long_enough():
    p = ScheduleParameters(secondary_duration=20.0, noise_period=15.0, noise_offset_min=1.0,
                           noise_offset_max=12.0)
    for s in schedules(p):
        offset = s.noise_start - s.secondary_start
        assert 1.0 - ROUNDING <= offset <= 5.0 + ROUNDING
        assert s.noise_start + s.noise_period <= s.secondary_start + 20.0 + ROUNDING


@pytest.mark.parametrize("duration,offset_min,offset_max", [(10.0, 3.0, 12.0),
                                                            (10.0, 3.0, 8.0),
                                                            (5.0, 4.0, 4.5)])
def test_a_window_shorter_than_the_noise_still_has_the_noise_start_inside_it(
        duration, offset_min, offset_max):
    p = ScheduleParameters(secondary_duration=duration, noise_period=15.0,
                           noise_offset_min=offset_min, noise_offset_max=offset_max)
    for s in schedules(p):
        assert s.secondary_start <= s.noise_start < s.secondary_start + duration, s
        # As early as it may: it cannot end inside the window, so it overlaps it the most.
        assert s.noise_start - s.secondary_start == pytest.approx(offset_min, abs=ROUNDING)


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

def _node_module(name):
    pytest.importorskip("caa_mi_msgs.msg", reason="caa_mi_msgs is not built: run "
                        "scripts/setup.sh and source devel/setup.bash")
    return pytest.importorskip(name)


def test_director_yaml_equals_code_defaults():
    director = _node_module("caa_mi_sim.ros.director_node")
    defaults = {}
    for cls in (director.DirectorParameters, ScheduleParameters):
        defaults.update({f.name: f.default for f in dataclasses.fields(cls)})
        cls().validate()
    check_documented(config("director.yaml"), defaults)


def test_simulated_operator_yaml_equals_code_defaults():
    node = _node_module("caa_mi_sim.ros.simulated_operator_node")
    cls = node.SimulatedOperatorParameters
    cls().validate()
    check_documented(config("simulated_operator.yaml"),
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
    assert record_command("/bags/t.bag", ["scan", "odom"], "lz4", ["__name:=rec"]) == [
        "rosbag", "record", "-O", "/bags/t.bag", "--lz4", "scan", "odom", "__name:=rec"]
    assert record_command("t.bag", ["scan"]) == ["rosbag", "record", "-O", "t.bag", "--lz4",
                                                 "scan"]
    assert record_command("t.bag", ("scan",), "bz2") == ["rosbag", "record", "-O", "t.bag",
                                                         "--bz2", "scan"]
    assert record_command("t.bag", ["scan"], "none") == ["rosbag", "record", "-O", "t.bag",
                                                         "scan"]


def test_record_command_of_the_record_file():
    topics, compression = recorded_topics()
    command = record_command("trial.bag", topics, compression, ("__log:=x",))
    assert command[:5] == ["rosbag", "record", "-O", "trial.bag", "--lz4"]
    assert command[5:-1] == topics and command[-1] == "__log:=x"


def test_the_recorder_reports_a_malformed_topic_file(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("topics: scan\n")
    code = recorder_main(["--bag", str(tmp_path / "t.bag"), "--topics", str(path),
                          "__name:=trial_recorder"])
    assert code == 2
    assert "broken.yaml" in capsys.readouterr().err
    assert not (tmp_path / "t.bag").exists()
