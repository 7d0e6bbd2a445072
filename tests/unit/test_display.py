"""The operator display's text, colours and footprint (caa_mi.display), and its config."""
import dataclasses
import os

import pytest
import yaml
from yaml_defaults import check_documented

from caa_mi import display
from caa_mi.display import OperatorDisplayParameters, footprint_corners, status_text
from caa_mi.fuzzy import config_dir
from caa_mi.loa import Initiator, Level

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_yaml_equals_code_defaults():
    with open(os.path.join(config_dir(), "operator_display.yaml")) as stream:
        documented = yaml.safe_load(stream)
    check_documented(documented,
                     {f.name: f.default for f in dataclasses.fields(OperatorDisplayParameters)})
    OperatorDisplayParameters().validate()


def test_footprint_defaults_are_move_base_footprint():
    # The drawn footprint must be the one the planner checks, or the operator misjudges gaps.
    with open(os.path.join(ROOT, "src", "caa_mi_sim", "config", "move_base.yaml")) as stream:
        move_base = yaml.safe_load(stream)
    p = OperatorDisplayParameters()
    assert p.footprint_length == move_base["footprint_length"]
    assert p.footprint_width == move_base["footprint_width"]


@pytest.mark.parametrize("name,value", [("rate", 0.0), ("footprint_length", -1.0),
                                        ("footprint_width", float("nan")),
                                        ("text_height", 0.0), ("timeout", float("inf")),
                                        ("text_z", float("nan")), ("robot_frame", "")])
def test_validate_names_the_bad_parameter(name, value):
    with pytest.raises(ValueError, match=name):
        OperatorDisplayParameters(**{name: value}).validate()


@pytest.mark.parametrize("level,initiator,expected", [
    (Level.TELEOP, Initiator.OPERATOR, "LOA: TELEOPERATION (switched by operator)"),
    (Level.AUTONOMY, Initiator.AI, "LOA: AUTONOMY (switched by AI)"),
    (Level.STOP, Initiator.SYSTEM, "LOA: STOPPED (switched by system)"),
    (None, None, "LOA: unknown (no loa_state yet)"),
    (7, 1, "LOA: level 7? (switched by operator)"),
    (1, 9, "LOA: TELEOPERATION (switched by initiator 9?)"),
])
def test_level_line(level, initiator, expected):
    assert display.level_line(level, initiator) == expected


@pytest.mark.parametrize("speed,expected", [(0.4249, "Speed: 0.42 m/s"),
                                            (-0.2, "Speed: -0.20 m/s"),
                                            (-0.001, "Speed: 0.00 m/s"),
                                            (None, "Speed: no odometry"),
                                            (float("nan"), "Speed: no odometry")])
def test_speed_line(speed, expected):
    assert display.speed_line(speed) == expected


@pytest.mark.parametrize("status,text,expected", [
    (None, "", "no goal"),
    (display.PENDING, "", "goal pending"),
    (display.ACTIVE, "This goal has been accepted", "goal active"),
    (display.SUCCEEDED, "Goal reached.", "goal reached"),
    (display.PREEMPTED, "", "goal cancelled"),
    (display.ABORTED, "no path to the goal", "aborted: no path to the goal"),
    (display.ABORTED, "", "aborted"),
    (display.REJECTED, "goal outside the map", "rejected: goal outside the map"),
    (display.RECALLED, "", "goal recalled"),
    (display.LOST, "", "goal lost"),
    (42, "odd", "status 42: odd"),
])
def test_goal_phrase(status, text, expected):
    assert display.goal_phrase(status, text) == expected


def test_every_actionlib_status_has_a_phrase():
    # The numbers are copied from actionlib_msgs/GoalStatus; check them against the message
    # where it is installed, so a renumbering cannot go unnoticed.
    goal_status = pytest.importorskip("actionlib_msgs.msg").GoalStatus
    for name in ("PENDING", "ACTIVE", "PREEMPTED", "SUCCEEDED", "ABORTED", "REJECTED",
                 "PREEMPTING", "RECALLING", "RECALLED", "LOST"):
        assert getattr(display, name) == getattr(goal_status, name), name
        assert not display.goal_phrase(getattr(goal_status, name)).startswith("status ")


def test_status_text_lines_and_colour_per_level():
    s = status_text(Level.AUTONOMY, Initiator.AI, 0.31, display.ACTIVE, "")
    assert s.lines == ["LOA: AUTONOMY (switched by AI)", "Speed: 0.31 m/s",
                       "Navigation: goal active"]
    assert s.text == "\n".join(s.lines)
    colours = {level: status_text(level, Initiator.OPERATOR, 0.0, None).colour
               for level in Level}
    assert len(set(colours.values())) == len(Level)  # each LOA has its own colour
    assert status_text(None, None, None, None).colour == display.UNKNOWN_COLOUR
    assert status_text(9, 0, None, None).colour == display.UNKNOWN_COLOUR
    for colour in list(colours.values()) + [display.UNKNOWN_COLOUR]:
        assert len(colour) == 4 and all(0.0 <= c <= 1.0 for c in colour)
        assert colour[3] == 1.0


def test_status_text_without_navigation_status():
    s = status_text(Level.TELEOP, Initiator.OPERATOR, None, None, navigation=False)
    assert s.lines[1:] == ["Speed: no odometry", "Navigation: no status"]
    assert status_text(Level.TELEOP, 1, 0.0, None).lines[2] == "Navigation: no goal"


def test_latest_goal_is_the_newest_stamp_and_the_later_on_a_tie():
    assert display.latest_goal([]) is None
    statuses = [(5.0, display.SUCCEEDED, "old"), (9.0, display.ACTIVE, "new"),
                (7.0, display.ABORTED, "middle")]
    assert display.latest_goal(statuses) == (9.0, display.ACTIVE, "new")
    tie = [(3.0, display.PREEMPTED, "first"), (3.0, display.ACTIVE, "second")]
    assert display.latest_goal(tie)[2] == "second"


def test_goal_memory_keeps_a_finished_goal_until_the_next():
    memory = display.GoalMemory()
    assert memory.update([]) is None
    assert memory.update([(1.0, display.ACTIVE, "")]) == (display.ACTIVE, "")
    assert memory.update([(1.0, display.ABORTED, "no path")]) == (display.ABORTED, "no path")
    # actionlib forgets the goal after a few seconds; the operator must still see why.
    assert memory.update([]) == (display.ABORTED, "no path")
    assert memory.update([(1.0, display.ABORTED, "no path"), (8.0, display.PENDING, "")]) \
        == (display.PENDING, "")
    # A goal that vanishes while active (move_base restarted) was not seen to end.
    assert memory.update([]) is None


def test_planar_speed():
    assert display.planar_speed(0.3, 0.4) == pytest.approx(0.5)
    assert display.planar_speed(-0.3, 0.0) == pytest.approx(-0.3)
    assert display.planar_speed(0.0, 0.0) == 0.0


def test_footprint_corners():
    corners = footprint_corners(0.99, 0.67)
    assert corners == [(0.495, 0.335), (-0.495, 0.335), (-0.495, -0.335), (0.495, -0.335)]
    # Counter-clockwise (positive shoelace area) and the right size.
    area = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1)
               in zip(corners, corners[1:] + corners[:1])) / 2.0
    assert area == pytest.approx(0.99 * 0.67)
    for bad in ((0.0, 1.0), (1.0, -1.0), (float("nan"), 1.0), (1.0, float("inf"))):
        with pytest.raises(ValueError):
            footprint_corners(*bad)


def test_rviz_config_shows_the_display_topics():
    # The node's topics as launch/display.launch names it, and move_base's current goal.
    with open(os.path.join(ROOT, "rviz", "operator.rviz")) as stream:
        config = yaml.safe_load(stream)
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "map"
    topics = {d["Class"]: d.get("Topic", d.get("Marker Topic"))
              for d in manager["Displays"] if d.get("Enabled")}
    assert topics["rviz/Marker"] == "operator_display/status"
    assert topics["rviz/Polygon"] == "operator_display/footprint"
    assert topics["rviz/Pose"] == "move_base/current_goal"
    plans = {d["Name"]: d["Topic"] for d in manager["Displays"] if d["Class"] == "rviz/Path"}
    assert plans["Robot plan"] == "operator_display/plan"  # relayed from display.launch's plan
