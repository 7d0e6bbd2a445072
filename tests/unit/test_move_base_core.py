"""caa_mi_sim.move_base.MoveBase: what the move_base node (and the lockstep trial) does
around its navigator each control cycle."""
from types import SimpleNamespace

import numpy as np
import pytest

from caa_mi_sim.move_base import MoveBase, Request
from caa_mi_sim.navigation.costmap import CostmapParameters
from caa_mi_sim.navigation.local_planner import LocalPlannerParameters
from caa_mi_sim.navigation.navigator import GoalState, NavigatorParameters

SIZE = 100  # cells of 0.1 m: an empty 10 m square with a wall around it


def empty_room():
    cells = np.zeros((SIZE, SIZE), dtype=np.int16)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    return cells.ravel().tolist()


def core(window_from_command=False):
    move_base = MoveBase(NavigatorParameters(), LocalPlannerParameters(), CostmapParameters(),
                         window_from_command)
    move_base.set_map(empty_room(), SIZE, SIZE, 0.1, (0.0, 0.0))
    return move_base


def test_a_bad_map_is_rejected_with_the_reason_and_the_old_one_kept():
    move_base = MoveBase(NavigatorParameters(), LocalPlannerParameters(), CostmapParameters())
    assert move_base.no_map_reason("/map") == "no map yet on /map"
    with pytest.raises(ValueError, match="the map on /map was rejected: 3 cells for 2 x 2"):
        move_base.set_map([0, 0, 0], 2, 2, 0.1, (0.0, 0.0), "/map")
    assert move_base.no_map_reason("/map") == "the map on /map was rejected: 3 cells for 2 x 2"
    move_base.set_map(empty_room(), SIZE, SIZE, 0.1, (0.0, 0.0), "/map")
    navigator = move_base.navigator
    with pytest.raises(ValueError):
        move_base.set_map([0], 2, 2, 0.1, (0.0, 0.0), "/map")
    assert move_base.navigator is navigator


def test_a_new_goal_wins_over_a_preempt_raised_with_it_and_each_is_taken_once():
    move_base = core()
    assert move_base.take_request() is None
    move_base.flag_preempt()
    move_base.flag_goal()
    assert move_base.take_request() is Request.GOAL
    assert move_base.take_request() is None
    move_base.flag_preempt()
    assert move_base.take_request() is Request.PREEMPT
    assert move_base.take_request() is None


def test_a_goal_at_a_non_finite_position_is_refused_with_the_reason():
    assert core().start_goal(float("nan"), 1.0, 0.0, (5.0, 5.0, 0.0), 0.0) == (
        None, "the goal's position is not finite")


def test_the_idle_zero_is_due_once_after_an_active_goal():
    move_base = core()
    assert not move_base.idle()
    step, _ = move_base.start_goal(8.0, 5.0, 0.0, (2.0, 5.0, 0.0), 0.0)
    assert step.status == GoalState.ACTIVE
    step, _ = move_base.update((2.0, 5.0, 0.0), 0.2)
    assert step.status == GoalState.ACTIVE and step.linear > 0
    assert move_base.idle() and not move_base.idle()


def test_the_expert_starts_each_cycle_from_its_own_last_command_not_odometry():
    """A stalled robot's odometry is zero; the expert plans on as an ideal robot would."""
    for window_from_command in (False, True):
        move_base = core(window_from_command)
        move_base.start_goal(8.0, 5.0, 0.0, (2.0, 5.0, 0.0), 0.0)
        seen = []
        original = move_base.navigator.update
        move_base.navigator.update = lambda pose, velocity, now: (
            seen.append(velocity), original(pose, velocity, now))[1]
        move_base.set_odometry(0.0, 0.0)
        first, _ = move_base.update((2.0, 5.0, 0.0), 0.2)
        move_base.update((2.0, 5.0, 0.0), 0.4)
        assert seen[0] == (0.0, 0.0)
        assert seen[1] == ((first.linear, first.angular) if window_from_command else (0.0, 0.0))


def test_a_scan_is_taken_once_and_marks_the_costmap_from_its_origin():
    move_base = core()
    scan = SimpleNamespace(angle_min=0.0, angle_increment=0.1, ranges=[1.0], range_min=0.1,
                           range_max=30.0)
    move_base.set_scan(scan)
    assert move_base.take_scan() is scan and move_base.take_scan() is None
    costmap = move_base.navigator.costmap
    before = costmap.costs.copy()
    move_base.integrate_scan(scan, (5.0, 5.0, np.pi / 2))  # the return lies at (5, 6)
    row, col = costmap.world_to_cell(5.0, 6.0)
    assert costmap.costs[row, col] > before[row, col]
