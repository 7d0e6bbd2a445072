"""caa_mi_sim.operator_station: the simulated operator's display and joystick, as its node
and the lockstep trial both use them."""
import math
from types import SimpleNamespace

import pytest

from caa_mi.loa import Level
from caa_mi.teleop import TeleopParameters
from caa_mi_sim.operator_model import Action
from caa_mi_sim.operator_profile import OperatorProfile
from caa_mi_sim.operator_model import Observation
from caa_mi_sim.operator_station import (PRESS_DURATION, Joystick, head_pose_fields,
                                         laser_clearances, make_operator, newest_goal_status,
                                         observe_goal_status, observe_scan)


def test_clearances_are_the_nearest_return_ahead_and_to_either_side():
    angles = [-1.2, -0.6, 0.0, 0.3, 0.6, 1.2, 2.0]
    ranges = [2.0, 3.0, 5.0, 4.0, 1.5, 1.0, 0.2]  # 2.0 rad is beyond 3 sectors: unseen
    assert _clearances(angles, ranges) == (4.0, 1.0, 2.0)


def _clearances(angles, ranges):
    # laser_clearances takes evenly spaced beams: lay them on a 0.1 rad grid
    grid = [round(-1.5 + 0.1 * i, 6) for i in range(36)]
    values = [math.inf] * len(grid)
    for angle, value in zip(angles, ranges):
        values[min(range(len(grid)), key=lambda i: abs(grid[i] - angle))] = value
    return laser_clearances(values, -1.5, 0.1, 0.1, 0.5)


def test_returns_below_range_min_and_no_returns_are_not_obstacles():
    assert laser_clearances([0.05, math.inf, math.nan], -0.1, 0.1, 0.1, 0.5) == (
        math.inf, math.inf, math.inf)


def test_what_the_model_sees_of_the_goal_list_and_the_scan():
    # The messages as duck types: actionlib_msgs/GoalStatusArray, sensor_msgs/LaserScan.
    def goal(stamp, status):
        return SimpleNamespace(goal_id=SimpleNamespace(stamp=SimpleNamespace(
            to_sec=lambda: stamp)), status=status)
    succeeded, active = 3, 1
    obs = Observation(t=0.0, started=True)
    observe_goal_status(obs, SimpleNamespace(status_list=[goal(5.0, succeeded),
                                                          goal(9.0, active)]))
    assert obs.goal_status == active
    observe_goal_status(obs, SimpleNamespace(status_list=[]))  # actionlib dropped it: shown
    assert obs.goal_status == active
    observe_scan(obs, SimpleNamespace(angle_min=-0.1, angle_increment=0.1, range_min=0.1,
                                      ranges=[3.0, 2.0, 9.0]), 0.5)
    assert (obs.front_clearance, obs.left_clearance, obs.right_clearance) == (
        2.0, math.inf, math.inf)


def test_the_newest_goal_gives_the_status_and_none_without_goals():
    assert newest_goal_status([(3.0, 4), (5.0, 1), (1.0, 3)]) == 1
    assert newest_goal_status(iter([])) is None


def test_a_press_is_held_for_its_duration_and_no_second_one_starts_meanwhile():
    mapping = TeleopParameters()
    joystick = Joystick(mapping)
    assert len(joystick.buttons) > mapping.button_teleop
    assert joystick.apply(Action(0.5, -0.2, button=Level.AUTONOMY), 10.0) is Level.AUTONOMY
    assert joystick.axes[mapping.linear_axis] == 0.5
    assert joystick.axes[mapping.angular_axis] == -0.2
    assert joystick.buttons[mapping.button_autonomy] == 1
    assert joystick.apply(Action(button=Level.TELEOP), 10.05) is None
    assert joystick.buttons[mapping.button_teleop] == 0
    assert joystick.apply(Action(), 10.0 + PRESS_DURATION) is None
    assert joystick.buttons[mapping.button_autonomy] == 0
    assert joystick.apply(Action(button=Level.TELEOP), 10.3) is Level.TELEOP


def test_a_disabled_button_is_never_pressed():
    joystick = Joystick(TeleopParameters(button_stop=-1))
    assert joystick.apply(Action(button=Level.STOP), 0.0) is None
    assert sum(joystick.buttons) == 0


def test_the_model_waits_for_the_waypoints_and_refuses_too_few():
    info = SimpleNamespace(names=["A", "B"], radius=1.0)
    profile, mapping = OperatorProfile(), TeleopParameters()
    assert make_operator(profile, info.names, None, info.radius, mapping, 1) is None
    with pytest.raises(ValueError, match="trial/info names 2 waypoints but /wp shows 1"):
        make_operator(profile, info.names, [(0.0, 0.0)], info.radius, mapping, 1, "/wp")
    model = make_operator(profile, info.names, [(0.0, 0.0), (1.0, 2.0)], info.radius,
                          mapping, 1)
    assert model.waypoints == [("A", 0.0, 0.0), ("B", 1.0, 2.0)]
    assert make_operator(profile, [], None, info.radius, mapping, 1).waypoints == []


def test_a_lost_face_has_no_pitch_roll_or_confidence():
    assert head_pose_fields(True, 12.0) == {"face_found": True, "yaw": 12.0, "pitch": 0.0,
                                            "roll": 0.0, "confidence": 0.9}
    lost = head_pose_fields(False, math.nan)
    assert lost["confidence"] == 0.0 and math.isnan(lost["pitch"]) and math.isnan(lost["roll"])
