"""Navigation core: planner optimality, abort reasons, laser handling, noise, a full drive."""
import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from caa_mi_sim.grid import world_to_cells
from caa_mi_sim.laser_noise import LaserNoise
from caa_mi_sim.navigation.costmap import INSCRIBED, LETHAL, Costmap
from caa_mi_sim.navigation import global_planner
from caa_mi_sim.navigation.global_planner import plan, traversal_costs
from caa_mi_sim.navigation.local_planner import LocalPlanner, LocalPlannerParameters
from caa_mi_sim.navigation.navigator import (GoalState, Navigator, NavigatorParameters,
                                             RecoveryStage, goal_yaw)
from caa_mi_sim.physics import Simulation
from caa_mi_sim.world import parse_world, rasterize


def dijkstra_cost(cells, start, goal):
    """The oracle: the same 8-connected graph, edge = mean of the two cells x step length."""
    rows, cols = cells.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    src, dst, weight = [], [], []
    for dr, dc in [(0, 1), (1, 0), (1, 1), (1, -1)]:
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = cells[r0:r1, c0:c1]
        b = cells[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        w = (a + b) / 2 * math.hypot(dr, dc)
        ok = np.isfinite(w)
        ia, ib = index[r0:r1, c0:c1][ok], index[r0 + dr:r1 + dr, c0 + dc:c1 + dc][ok]
        src += [ia, ib]
        dst += [ib, ia]
        weight += [w[ok], w[ok]]
    graph = coo_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
                       shape=(rows * cols, rows * cols)).tocsr()
    return dijkstra(graph, indices=index[start])[index[goal]]


def random_costmap(seed, size=60):
    rng = np.random.default_rng(seed)
    static = np.where(rng.random((size, size)) < 0.12, 100, 0)
    static[0, 0] = static[-1, -1] = 0
    costmap = Costmap(static, 0.1, (0.0, 0.0))
    costmap.costs[:] = np.where(static == 100, LETHAL, rng.integers(0, 253, (size, size)) *
                                (rng.random((size, size)) < 0.3)).astype(np.uint8)
    costmap.costs[0, 0] = costmap.costs[-1, -1] = 0
    return costmap


@pytest.mark.parametrize("seed", range(8))
def test_plan_cost_equals_dijkstra(seed):
    costmap = random_costmap(seed)
    start, goal = (0.05, 0.05), (5.95, 5.95)
    result = plan(costmap, start, goal)
    expected = dijkstra_cost(traversal_costs(costmap.costs), (0, 0), (59, 59))
    if math.isinf(expected):
        assert not result.ok and "no path" in result.reason
    else:
        assert result.ok
        assert result.cost / costmap.resolution == pytest.approx(expected, rel=0.01)
        steps = np.diff(np.array(result.points), axis=0)
        assert np.all(np.hypot(*steps.T) <= 0.1 * math.sqrt(2) + 1e-9)  # 8-connected


def box_world(extra_walls=()):
    walls = [[-5, -5, 5, -5], [5, -5, 5, 5], [5, 5, -5, 5], [-5, 5, -5, -5]] + list(extra_walls)
    return parse_world({"bounds": [-5, -5, 5, 5], "walls": walls,
                        "obstacles": [{"center": [2, 2], "size": [1, 1, 1], "mapped": True}],
                        "robot": {"start": [-3, 0, 0]}})


def navigator_for(world):
    grid = rasterize(world, include_unmapped=False)
    return Navigator(Costmap(grid.cells, grid.resolution, grid.origin), LocalPlanner())


@pytest.mark.parametrize("goal,reason", [((9.0, 0.0), "outside the map"),
                                         ((2.0, 2.0), "in an obstacle")])
def test_bad_goals_abort_at_once_with_a_reason(goal, reason):
    nav = navigator_for(box_world())
    step = nav.set_goal(goal[0], goal[1], 0.0, (-3.0, 0.0, 0.0), 0.0)
    assert step.status == GoalState.ABORTED and reason in step.reason
    assert nav.set_goal(3.0, -3.0, 0.0, (-3.0, 0.0, 0.0), 1.0).status == GoalState.ACTIVE


def standing_still(nav, pose, until):
    """(time, step) per 0.2 s cycle for a robot that stays at ``pose``, until the goal stops
    being active or ``until``."""
    steps, t = [], 0.0
    while t < until:
        t = round(t + 0.2, 6)
        steps.append((t, nav.update(pose, (0.0, 0.0), t)))
        if steps[-1][1].status != GoalState.ACTIVE:
            break
    return steps


def test_walled_off_goal_aborts_after_the_recoveries_then_serves_the_next():
    nav = navigator_for(box_world(extra_walls=[[1, -5, 1, 5]]))
    pose = (-3.0, 0.0, 0.0)
    assert nav.set_goal(3.0, 0.0, 0.0, pose, 0.0).status == GoalState.ACTIVE
    steps = standing_still(nav, pose, 60.0)
    t_end, last = steps[-1]
    assert last.status == GoalState.ABORTED and "no path" in last.reason
    assert "after clearing the costmap and rotating in place" in last.reason
    recoveries = [(t, s.reason) for t, s in steps if s.reason.startswith("recovery")]
    cleared = next(t for t, r in recoveries if r == "recovery: costmap cleared")
    rotating = next(t for t, r in recoveries if r == "recovery: rotating")
    assert cleared == pytest.approx(nav.p.planner_patience + 0.2, abs=0.01)
    # The patience is not renewed: the next failed plan rotates at once (as move_base).
    assert rotating - cleared <= 1.0 / nav.p.planner_frequency + 0.2 + 1e-6
    assert t_end == pytest.approx(rotating + 2 * math.pi / nav.p.recovery_rotation_speed,
                                  abs=1.0 / nav.p.planner_frequency + 0.21)
    for t, step in steps:  # still, but for the rotation in place
        rotating_now = step.reason == "recovery: rotating"
        expected = (0.0, nav.p.recovery_rotation_speed) if rotating_now else (0.0, 0.0)
        assert (step.linear, step.angular) == expected, t
    assert nav.set_goal(-1.0, 3.0, 0.0, pose, t_end).status == GoalState.ACTIVE


def test_phantom_obstacles_walling_the_robot_in_are_cleared_and_the_goal_driven_to():
    # Laser noise can leave a ring of phantom hits that no clean beam crosses again.
    nav = navigator_for(box_world())
    pose = (-3.0, 0.0, 0.0)
    angles = np.linspace(-math.pi, math.pi, 541)
    nav.costmap.update_from_scan(pose[:2], angles, np.full(541, 0.8), 0.1, 30.0)
    assert not nav.make_plan(pose[:2], (3.0, 0.0)).ok
    assert nav.set_goal(3.0, 0.0, 0.0, pose, 0.0).status == GoalState.ACTIVE
    steps = standing_still(nav, pose, nav.p.planner_patience + 2.0)
    assert all(s.status == GoalState.ACTIVE for _, s in steps)
    cleared = next(t for t, s in steps if s.reason == "recovery: costmap cleared")
    assert cleared == pytest.approx(nav.p.planner_patience + 0.2, abs=0.01)
    assert nav.costmap.obstacles.sum() == 0
    assert any(s.linear > 0 for t, s in steps if t > cleared), "it did not drive off"
    assert nav.recovery is RecoveryStage.CLEARED


def test_scan_marks_clears_and_ignores_bad_beams():
    costmap = Costmap(np.zeros((100, 100)), 0.05, (0.0, 0.0))
    angles = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    costmap.update_from_scan((2.5, 2.5), angles, [1.0, np.nan, np.inf, -np.inf, 0.05, 40.0],
                             0.1, 30.0)
    assert costmap.obstacles.sum() == 1 and costmap.cost_at(3.5, 2.5) == LETHAL
    assert costmap.cost_at(3.2, 2.5) == INSCRIBED            # inflated within 0.4 m
    assert 0 < costmap.cost_at(3.5 - 0.55, 2.5) < INSCRIBED  # decaying beyond it
    costmap.update_from_scan((2.5, 2.5), angles[:1], [np.inf], 0.1, 30.0)  # nothing there now
    assert costmap.obstacles.sum() == 0
    costmap.update_from_scan((2.5, 2.5), np.linspace(0, 6, 541), np.full(541, np.nan), 0.1, 30)
    assert costmap.obstacles.sum() == 0


def test_navigates_around_unmapped_debris_with_nan_beams():
    world = parse_world({"bounds": [-6, -6, 6, 6],
                         "walls": [[-6, -6, 6, -6], [6, -6, 6, 6], [6, 6, -6, 6], [-6, 6, -6, -6]],
                         "obstacles": [{"center": [0, 0], "size": [0.8, 2.0, 0.6],
                                        "mapped": False}],
                         "robot": {"start": [-4, 0, 0]}})
    sim = Simulation(world)
    try:
        nav = navigator_for(world)
        laser = sim.laser
        base = laser.angle_min + np.arange(laser.beams) * laser.angle_increment
        nav.set_goal(4.0, 0.0, 0.0, sim.pose(), sim.time)
        while nav.status == GoalState.ACTIVE and sim.time < 90:
            ranges = sim.scan()
            ranges[::3] = np.nan  # a third of the beams are garbage
            (ox, oy, _), yaw = sim.laser_origin()
            nav.costmap.update_from_scan((ox, oy), base + yaw, ranges, laser.range_min,
                                         laser.range_max)
            step = nav.update(sim.pose(), sim.body_velocity(), sim.time)
            for _ in range(20):
                sim.drive.command(step.linear, step.angular, sim.time)
                sim.step()
        assert nav.status == GoalState.SUCCEEDED, nav.reason
        assert sim.collisions == 0
        assert math.hypot(sim.pose()[0] - 4.0, sim.pose()[1]) <= 0.3
    finally:
        sim.close()


def test_laser_noise():
    noise = LaserNoise(sigma_fraction=0.3, noise_period=15.0, seed=1)
    ranges = np.array([5.0] * 2000 + [29.5, 0.15, np.inf, np.nan])
    assert np.array_equal(noise.apply(ranges, 0.1, 30.0, 0.0), ranges, equal_nan=True)
    noise.trigger(10.0)
    assert noise.active(24.9) and not noise.active(25.0)
    noisy = noise.apply(ranges, 0.1, 30.0, 12.0)
    assert np.std(noisy[:2000]) == pytest.approx(1.5, rel=0.1)  # 0.3 x 5 m
    assert noisy[:-2].max() <= 30.0 and noisy[:2000].min() >= 0.1
    assert np.isinf(noisy[-2]) and np.isnan(noisy[-1])
    low = noise.apply(np.full(1000, 0.11), 0.1, 30.0, 12.0)
    assert low.min() >= 0.1
    # About 38% of these beams fall below range_min (z < -0.01 / 0.033): each keeps its old
    # range exactly, rather than being clamped to range_min or dropped.
    assert 250 < np.count_nonzero(low == 0.11) < 500
    assert not np.any(low == 0.1)
    with pytest.raises(ValueError):
        LaserNoise(noise_period=0)


def test_laser_noise_reconfigured_while_running():
    noise = LaserNoise(sigma_fraction=0.3, noise_period=15.0, seed=1)
    noise.trigger(0.0)
    noise.configure(0.0, 5.0)
    ranges = np.full(100, 5.0)
    assert np.array_equal(noise.apply(ranges, 0.1, 30.0, 1.0), ranges)  # sigma 0: clean
    assert noise.active(14.0)  # the running period keeps its end
    noise.trigger(20.0)
    assert not noise.active(25.0)  # the new period from the next trigger
    with pytest.raises(ValueError, match="noise_period"):
        noise.configure(0.3, 0.0)
    assert noise.noise_period == 5.0


def test_corridor_search_falls_back_when_the_coarse_plan_misleads(monkeypatch):
    # A one-cell wall vanishes in the coarse grid (each coarse cell is as cheap as its
    # cheapest fine cell), so the coarse plan goes straight through it; the only gap is
    # far outside that corridor. The pessimistic coarse plan (each coarse cell as dear as
    # its dearest) goes round, and its corridor holds the path: no search of the whole grid.
    static = np.zeros((100, 100))
    static[:96, 51] = 100
    costmap = Costmap(static, 0.05, (0.0, 0.0))
    costmap.costs[:] = np.where(static == 100, LETHAL, 0).astype(np.uint8)
    searched, search = [], global_planner._search

    def recorded(costs, goal, cost_factor, mask=None, start=None):
        searched.append(mask is not None)  # False: the whole grid
        return search(costs, goal, cost_factor, mask, start)
    monkeypatch.setattr(global_planner, "_search", recorded)
    start, goal = (0.525, 0.525), (4.525, 0.525)
    result = plan(costmap, start, goal)
    assert result.ok
    assert searched == [True, True]  # two corridors, the second one holding the path
    assert max(y for _, y in result.points) > 4.75  # through the gap at the far end
    expected = dijkstra_cost(traversal_costs(costmap.costs), (10, 10), (10, 90))
    assert result.cost / costmap.resolution == pytest.approx(expected, rel=0.01)


def test_a_robot_walled_in_has_no_path_without_a_search(monkeypatch):
    # Phantom hits all round, closer than the inscribed radius: no cell next to the
    # robot's can be crossed. The whole grid's search agrees there is no path.
    costmap = Costmap(np.zeros((100, 100)), 0.05, (0.0, 0.0))
    angles = np.linspace(-math.pi, math.pi, 541)
    costmap.update_from_scan((2.5, 2.5), angles, np.full(541, 0.3), 0.1, 30.0)
    _, route = global_planner._search(costmap.costs, (50, 90), 3.0).route((50, 50))
    assert route is None
    monkeypatch.setattr(global_planner, "_search", lambda *args: pytest.fail("searched"))
    result = plan(costmap, (2.5, 2.5), (4.5, 2.5))
    assert not result.ok and not result.goal_invalid
    assert "no path" in result.reason and "every cell around the robot" in result.reason


def test_corridor_plan_equals_the_full_search_on_the_arena():
    from caa_mi_sim.world import default_world_path, load_world
    grid = rasterize(load_world(default_world_path()), include_unmapped=True)
    costmap = Costmap(grid.cells, grid.resolution, grid.origin)
    for start, goal in (((-11, -11), (11, 11)), ((-8, -9), (8, 1.5)), ((0, 8), (-8, -1.5))):
        fast = plan(costmap, start, goal)
        full = plan(costmap, start, goal, coarse_factor=1)
        assert fast.ok and full.ok
        assert fast.cost == pytest.approx(full.cost, rel=0.01)


@pytest.mark.parametrize("seed", range(6))
def test_a_route_from_a_start_in_an_obstacle_costs_what_leaving_it_at_cost_1_does(seed):
    """The goal-rooted field's route from an impassable start: the oracle is Dijkstra from
    the start with the start's own cost set to 1."""
    costmap = random_costmap(seed)
    rng = np.random.default_rng(seed)
    cells = traversal_costs(costmap.costs)
    start = tuple(int(v) for v in rng.integers(1, 59, 2))
    costmap.costs[start] = LETHAL
    cells[start] = np.inf
    total, route = global_planner._search(costmap.costs, (59, 59), 3.0).route(start)
    cells[start] = 1.0
    expected = dijkstra_cost(cells, start, (59, 59))
    if math.isinf(expected):
        assert route is None
    else:
        assert total == pytest.approx(expected, rel=1e-9)
        assert tuple(route[0]) == start and tuple(route[-1]) == (59, 59)
        assert np.abs(np.diff(route, axis=0)).max() == 1  # 8-connected steps


def test_a_replan_to_the_same_goal_over_the_same_costs_is_a_traceback(monkeypatch):
    """With a PlanCache, a plan over the costs of the last one searches whole windows; plans
    after it from starts along the path search nothing while the costs stay the same, and
    cost what a plan of the whole grid does. A new obstacle on the path makes the next one
    search again, and go round it."""
    from caa_mi_sim.world import default_world_path, load_world
    grid = rasterize(load_world(default_world_path()), include_unmapped=True)
    costmap = Costmap(grid.cells, grid.resolution, grid.origin)
    cache = global_planner.PlanCache()
    goal = (8.0, 1.5)
    first = plan(costmap, (-8.0, -9.0), goal, cache=cache)  # stops at its start
    assert first.ok and not cache.fine
    steady = plan(costmap, (-8.0, -9.0), goal, cache=cache)  # the costs have not changed
    assert steady.ok and cache.fine[3].complete
    assert steady.cost == pytest.approx(first.cost, rel=1e-9)
    search = global_planner._search
    monkeypatch.setattr(global_planner, "_search", lambda *args: pytest.fail("searched"))
    starts = first.points[40::60]
    replans = [plan(costmap, start, goal, cache=cache) for start in starts]
    monkeypatch.setattr(global_planner, "_search", search)
    for start, again in zip(starts, replans):
        full = plan(costmap, start, goal, coarse_factor=1)
        assert again.ok and again.cost == pytest.approx(full.cost, rel=0.01)
        assert again.points[0] == pytest.approx(start) and again.points[-1] == goal
    start = first.points[100]
    blocked = first.points[160]
    row, col = costmap.world_to_cell(*blocked)
    costmap.obstacles[row - 3:row + 4, col - 3:col + 4] = True
    costmap.update_inflation()
    around = plan(costmap, start, goal, cache=cache)
    assert around.ok and around.cost == pytest.approx(
        plan(costmap, start, goal, coarse_factor=1).cost, rel=0.01)
    assert min(math.hypot(x - blocked[0], y - blocked[1]) for x, y in around.points) > 0.3


@pytest.mark.parametrize("seed", range(4))
def test_local_inflation_after_a_scan_equals_inflating_the_whole_grid(seed):
    """The costmap re-inflates only around each scan; the oracle inflates the whole grid."""
    rng = np.random.default_rng(seed)
    static = np.zeros((200, 200))
    static[rng.integers(0, 200, 40), rng.integers(0, 200, 40)] = 100
    costmap = Costmap(static, 0.05, (0.0, 0.0))
    for _ in range(6):
        origin = rng.uniform(-1.0, 11.0, 2)  # sometimes beside or outside the grid
        angles = np.linspace(-math.pi, math.pi, 360)
        ranges = rng.uniform(0.05, 4.0, 360)
        ranges[rng.integers(0, 360, 20)] = np.inf
        costmap.update_from_scan(origin, angles, ranges, 0.1, 30.0)
        windowed, distance = costmap.costs.copy(), costmap.lethal_distance.copy()
        costmap.update_from_scan(origin, angles, ranges, 0.1, 30.0)  # the same: no change
        assert np.array_equal(windowed, costmap.costs)
        costmap.update_inflation()
        assert np.array_equal(windowed, costmap.costs)
        assert costmap.obstacles.any()
        # The distance to lethal cells, exact within exact_distance and beyond it elsewhere.
        exact = costmap.lethal_distance
        near = exact <= costmap.exact_distance
        assert np.array_equal(distance[near], exact[near])
        assert (distance[~near] > costmap.exact_distance).all()


def _cleared_by_sampling(costmap, origin, angles, ranges, range_min, range_max):
    """The oracle of a scan's clearing: each beam sampled once a cell along its major axis
    (the axis it crosses faster), from its origin up to one cell short of its end (the
    raytrace range for no return), each sample's cell through world_to_cells, one at a time."""
    cleared = set()
    # numpy's sine of the array, as the costmap takes it (its SIMD loops may differ from
    # libm's by an ulp, which moves a sample across a cell's edge).
    sines, cosines = np.sin(angles), np.cos(angles)
    for sine, cosine, value in zip(sines, cosines, ranges):
        if np.isnan(value) or value == -np.inf or value < range_min:
            continue
        end = costmap.p.raytrace_range if (value == np.inf or value > range_max) \
            else min(value, costmap.p.raytrace_range)
        step = costmap.resolution / max(abs(cosine), abs(sine))
        k = 0
        while step * k < end - costmap.resolution:
            s = step * k
            cell = world_to_cells(origin[0] + cosine * s, origin[1] + sine * s,
                                  costmap.origin, costmap.resolution)
            if costmap.inside(*cell):
                cleared.add(cell)
            k += 1
    return cleared


@pytest.mark.parametrize("origin", [(5.0, 5.0), (0.4, 9.8), (-0.5, 5.0)])
def test_a_scan_clears_the_cells_its_beams_pass_through_inside_the_grid_or_at_its_edge(
        origin):
    rng = np.random.default_rng(1)
    costmap = Costmap(np.zeros((200, 200)), 0.05, (0.0, 0.0))
    costmap.obstacles[:] = True  # every cell a laser obstacle: what a scan clears shows
    angles = np.linspace(-math.pi, math.pi, 181)
    ranges = rng.uniform(0.05, 5.0, 181)
    ranges[::7] = np.inf
    ranges[::11] = np.nan
    expected = _cleared_by_sampling(costmap, origin, angles, ranges, 0.1, 30.0)
    costmap.update_from_scan(origin, angles, ranges, 0.1, 30.0)
    # Marking sets hits again; the oracle's cleared cells are the others the scan changed.
    hits = set(zip(*np.nonzero(costmap.obstacles)))
    cleared = {(r, c) for r, c in zip(*np.nonzero(~costmap.obstacles))}
    assert cleared == expected - hits and len(cleared) > 1000


@pytest.mark.parametrize("seed", range(4))
def test_path_distance_equals_the_distance_transform_of_the_path(seed):
    """The k-d tree's distances from cells to the path, against scipy's transform."""
    from scipy import ndimage
    rng = np.random.default_rng(seed)
    costmap = Costmap(np.zeros((120, 160)), 0.05, (-1.0, -2.0))
    turns = np.cumsum(rng.normal(0.0, 0.3, 80))
    path = np.cumsum(np.column_stack([np.cos(turns), np.sin(turns)]) * 0.05, axis=0)
    planner = LocalPlanner()
    planner.set_path(costmap, path.tolist())
    mask = np.ones(costmap.shape, dtype=bool)
    rows, cols = costmap.world_to_cell(path[:, 0], path[:, 1])
    ok = (rows >= 0) & (rows < 120) & (cols >= 0) & (cols < 160)
    mask[rows[ok], cols[ok]] = False
    oracle = ndimage.distance_transform_edt(mask)
    q_rows, q_cols = rng.integers(0, 120, 500), rng.integers(0, 160, 500)
    assert np.allclose(planner.path_distance(q_rows, q_cols), oracle[q_rows, q_cols])


def footprint_hits_everywhere(planner, costmap, xs, ys, th):
    """The oracle: the padded outline at every rollout pose, each point's cell looked up."""
    c, s = np.cos(th)[..., None], np.sin(th)[..., None]
    ox, oy = planner._outline[:, 0], planner._outline[:, 1]
    rows, cols = costmap.world_to_cell(xs[..., None] + c * ox - s * oy,
                                       ys[..., None] + s * ox + c * oy)
    within = (rows >= 0) & (rows < costmap.shape[0]) & (cols >= 0) & (cols < costmap.shape[1])
    lethal = np.zeros(rows.shape, dtype=bool)
    lethal[within] = costmap.costs[rows[within], cols[within]] == LETHAL
    return lethal.any(axis=(1, 2))


def test_footprint_check_of_the_poses_near_obstacles_equals_checking_every_pose():
    """Poses farther from every lethal cell than the outline reaches are skipped."""
    planner = LocalPlanner()
    outcomes = set()
    for seed in range(12):
        rng = np.random.default_rng(seed)
        cells = np.zeros((100, 100))
        cells[rng.integers(0, 100, 25), rng.integers(0, 100, 25)] = 100
        costmap = Costmap(cells, 0.05, (0.0, 0.0))
        n, steps = 189, 20
        x0, y0 = rng.uniform(-0.5, 5.5, 2)  # sometimes off the grid's edge
        th = rng.uniform(-math.pi, math.pi) + rng.uniform(-0.9, 0.9, n)[:, None] * \
            np.arange(1, steps + 1) * 0.1
        speed = rng.uniform(0.0, 0.5, n)[:, None]
        xs = x0 + np.cumsum(speed * np.cos(th) * 0.1, axis=1)
        ys = y0 + np.cumsum(speed * np.sin(th) * 0.1, axis=1)
        rows, cols = costmap.world_to_cell(xs, ys)
        hits = planner._footprint_hits(costmap, xs, ys, th, rows, cols)
        assert np.array_equal(hits, footprint_hits_everywhere(planner, costmap, xs, ys, th))
        outcomes.update(hits.tolist())
    assert outcomes == {True, False}  # rollouts that touch and rollouts that do not


def test_the_command_is_the_best_scored_rollout_whose_footprint_is_clear():
    """compute checks footprints lazily, best score first; the oracle checks every rollout's
    footprint everywhere and takes the lowest score (argmin: the first of equal ones)."""
    planner = LocalPlanner()
    passed_over = 0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        cells = np.zeros((100, 100))
        cells[rng.integers(0, 100, 60), rng.integers(0, 100, 60)] = 100
        costmap = Costmap(cells, 0.05, (0.0, 0.0))
        pose = (*rng.uniform(0.5, 4.5, 2), rng.uniform(-math.pi, math.pi))
        heading = rng.uniform(-math.pi, math.pi)
        planner.set_path(costmap, [(pose[0] + 0.1 * k * math.cos(heading),
                                    pose[1] + 0.1 * k * math.sin(heading)) for k in range(40)])
        velocity = (rng.uniform(0.0, 0.5), rng.uniform(-0.9, 0.9))
        r = planner.rollouts(costmap, pose, velocity, 0.2)
        clear = ~footprint_hits_everywhere(planner, costmap, r.xs, r.ys, r.th)
        score = np.where(clear, r.score, np.inf)
        expected = None
        if np.isfinite(score).any():
            best = int(np.argmin(score))
            expected = (float(r.v[best]), float(r.w[best]))
            passed_over += bool(np.isfinite(r.score).any() and best != np.argmin(r.score))
        assert planner.compute(costmap, pose, velocity, 0.2) == expected
    assert passed_over > 0  # some best-scored centre lines were refused by the footprint


def test_goal_yaw_normalises_a_nearly_unit_quaternion_and_refuses_the_rest():
    half = math.radians(60.0) / 2
    assert goal_yaw(0.0, 0.0, math.sin(half), math.cos(half)) == pytest.approx(math.radians(60))
    assert goal_yaw(0.0, 0.0, 0.0, 1.005) == pytest.approx(0.0)  # normalised
    for q, reason in (((0.0, 0.0, 0.0, 0.0), "not a unit quaternion"),
                      ((0.0, 0.0, 0.0, 2.0), "not a unit quaternion"),
                      ((0.0, 0.0, math.nan, 1.0), "not finite"),
                      ((math.sin(0.3), 0.0, 0.0, math.cos(0.3)), "off the vertical")):
        with pytest.raises(ValueError, match=reason):
            goal_yaw(*q)


def stuck_robot(parameters, until=120.0, stages=None, moves=()):
    """Drive a navigator for a robot that never moves: (time, step) per cycle until it
    stops being active. ``stages``, a list, gets the recovery stage after each cycle;
    ``moves``, (time, x), puts the robot at x from that cycle on."""
    grid = rasterize(box_world(), include_unmapped=False)
    nav = Navigator(Costmap(grid.cells, grid.resolution, grid.origin), LocalPlanner(),
                    parameters)
    pose = (-3.0, 0.0, 0.0)
    assert nav.set_goal(3.0, -3.0, 0.0, pose, 0.0).status == GoalState.ACTIVE
    moves = dict(moves)
    steps, t = [], 0.0
    while t < until:
        t = round(t + 0.2, 6)
        if t in moves:
            pose = (moves[t], 0.0, 0.0)
        step = nav.update(pose, (0.0, 0.0), t)
        steps.append((t, step))
        if stages is not None:
            stages.append(nav.recovery)
        if step.status != GoalState.ACTIVE:
            break
    return steps


def test_no_progress_clears_then_rotates_then_aborts():
    p = NavigatorParameters(oscillation_timeout=5.0, recovery_rotation_speed=1.0)
    steps = stuck_robot(p)
    recoveries = [(t, s.reason) for t, s in steps if s.reason.startswith("recovery")]
    cleared = next(t for t, r in recoveries if r == "recovery: costmap cleared")
    rotating = next(t for t, r in recoveries if r == "recovery: rotating")
    assert cleared == pytest.approx(5.2, abs=0.01)
    assert rotating == pytest.approx(cleared + 5.2, abs=0.01)
    for t, s in steps:  # the rotation turns in place at the recovery speed
        if rotating <= t < rotating + 2 * math.pi:
            assert (s.linear, s.angular) == (0.0, 1.0)
    t_end, last = steps[-1]
    assert last.status == GoalState.ABORTED
    assert last.reason.startswith("stuck at (-3.00, 0.00, yaw 0 deg): no progress for 5 s")
    assert t_end == pytest.approx(rotating + 2 * math.pi + 5.2, abs=0.25)


def test_recovery_stages_advance_in_their_named_order_each_named_in_the_reason():
    stages = []
    steps = stuck_robot(NavigatorParameters(oscillation_timeout=5.0), stages=stages)
    order = [stage for i, stage in enumerate(stages) if i == 0 or stage is not stages[i - 1]]
    assert order == list(RecoveryStage)
    for (_, step), stage in zip(steps, stages):
        if step.reason.startswith("recovery"):
            assert step.reason == "recovery: " + stage.value
    assert steps[-1][1].status == GoalState.ABORTED  # stuck once more after ROTATED


def test_progress_starts_the_recoveries_over():
    stages = []
    steps = stuck_robot(NavigatorParameters(oscillation_timeout=5.0), until=16.0,
                        stages=stages, moves=[(6.0, -2.0)])  # a metre of progress at 6 s
    stage_at = {t: stage for (t, _), stage in zip(steps, stages)}
    assert stage_at[5.8] is RecoveryStage.CLEARED and stage_at[6.0] is RecoveryStage.NONE
    # Stuck again, it clears the costmap again rather than going on to rotate.
    reasons = [step.reason for _, step in steps if step.reason.startswith("recovery")]
    assert reasons == ["recovery: costmap cleared"] * 2


def test_recovery_off_aborts_when_stuck_and_oscillation_off_never_is():
    off = stuck_robot(NavigatorParameters(oscillation_timeout=5.0,
                                          recovery_behavior_enabled=False))
    t_end, last = off[-1]
    assert last.status == GoalState.ABORTED and "recovery behaviours are off" in last.reason
    assert t_end == pytest.approx(5.2, abs=0.01)
    assert not any(s.reason.startswith("recovery") for _, s in off)
    never = stuck_robot(NavigatorParameters(oscillation_timeout=0.0, goal_timeout=0.0),
                        until=60.0)
    assert never[-1][1].status == GoalState.ACTIVE and never[-1][1].linear > 0  # still driving


def test_goal_timeout_aborts():
    steps = stuck_robot(NavigatorParameters(oscillation_timeout=0.0, goal_timeout=8.0))
    t_end, last = steps[-1]
    assert last.status == GoalState.ABORTED and "timed out after 8 s" in last.reason
    assert t_end == pytest.approx(8.2, abs=0.01)


def test_local_planner_keeps_the_footprint_off_a_post_its_centre_would_clear():
    """A post just left of the robot's front corner: turning left swings the corner into it
    while the centre stays outside the inscribed radius. Checked against an independent
    oracle: the post's centre inside the padded rectangle at any rollout step."""
    cells = np.zeros((80, 80), dtype=np.int8)  # 4 m x 4 m around the robot, 5 cm cells
    post = (0.575, 0.475)                       # one cell, 0.74 m from the robot's centre
    cells[int((post[1] + 2.0) / 0.05), int((post[0] + 2.0) / 0.05)] = 100
    costmap = Costmap(cells, 0.05, (-2.0, -2.0))
    assert costmap.cost_at(0.0, 0.0) < INSCRIBED
    left = [(0.05 * k * math.cos(1.2), 0.05 * k * math.sin(1.2)) for k in range(60)]
    planner = LocalPlanner()
    planner.set_path(costmap, left)
    p = planner.p
    half_l, half_w = p.footprint_length / 2 + p.footprint_padding, \
        p.footprint_width / 2 + p.footprint_padding

    def sweeps_the_post(v, w):
        for t in np.arange(p.sim_granularity, p.sim_time + 1e-9, p.sim_granularity):
            th = w * t
            x, y = ((v / w) * math.sin(th), (v / w) * (1 - math.cos(th))) if abs(w) > 1e-6 \
                else (v * t, 0.0)
            dx, dy = post[0] - x, post[1] - y
            u, s = dx * math.cos(th) + dy * math.sin(th), -dx * math.sin(th) + dy * math.cos(th)
            if abs(u) <= half_l + 0.025 and abs(s) <= half_w + 0.025:
                return True
        return False

    no_footprint = LocalPlanner(LocalPlannerParameters(footprint_length=0.01,
                                                       footprint_width=0.01,
                                                       footprint_padding=0.0))
    no_footprint.set_path(costmap, left)
    greedy = no_footprint.compute(costmap, (0.0, 0.0, 0.0), (0.3, 0.6), 0.2)
    assert greedy is not None and sweeps_the_post(*greedy)  # the case is a real one
    command = planner.compute(costmap, (0.0, 0.0, 0.0), (0.3, 0.6), 0.2)
    assert command is None or not sweeps_the_post(*command)


def test_a_costmap_snapshot_stays_as_it_was_while_the_costmap_updates():
    grid = rasterize(box_world(), include_unmapped=False)
    costmap = Costmap(grid.cells, grid.resolution, grid.origin)
    frozen = costmap.snapshot()
    angles = np.linspace(-0.5, 0.5, 21)
    costmap.update_from_scan((-3.0, 0.0), angles, np.full(21, 1.5), 0.1, 30.0)
    assert (costmap.costs != frozen.costs).any()  # the scan marked an obstacle ahead
    assert np.array_equal(frozen.costs, costmap.snapshot().costs) is False
    nav = Navigator(costmap, LocalPlanner())
    assert nav.make_plan((-3.0, 0.0), (3.0, 0.0), frozen).cost == \
        plan(frozen, (-3.0, 0.0), (3.0, 0.0)).cost
    assert nav.make_plan((-3.0, 0.0), (3.0, 0.0)).cost > \
        nav.make_plan((-3.0, 0.0), (3.0, 0.0), frozen).cost  # around the new obstacle


def _post_on_the_line(hysteresis):
    """A navigator whose goal lies straight beyond a post squarely on the line to it: the
    ways round either side cost the same. Returns (navigator, robot's pose)."""
    static = np.zeros((120, 120))
    static[55:65, 55:65] = 100   # a post at (2.75-3.25, 2.75-3.25) m
    nav = Navigator(Costmap(static, 0.05, (0.0, 0.0)), LocalPlanner(),
                    NavigatorParameters(plan_hysteresis=hysteresis))
    pose = (3.0, 0.8, math.pi / 2)
    assert nav.set_goal(3.0, 5.2, math.pi / 2, pose, 0.0).status == GoalState.ACTIVE
    return nav, pose


def _side(path):
    """-1 when a path passes the post on its west (x < 3), +1 east."""
    beside = [x for x, y in path if 2.75 <= y <= 3.25]
    return int(np.sign(np.mean(beside) - 3.0))


def _dearer(costmap, side, by):
    """Raise the costs beside the post on ``side`` by ``by`` (none made impassable), as the
    laser's fuller view of the side the robot faces does."""
    band = costmap.costs[45:75, 10:55] if side < 0 else costmap.costs[45:75, 65:110]
    passable = band < INSCRIBED
    band[passable] = np.minimum(band[passable].astype(int) + by, INSCRIBED - 1)


def test_a_replan_keeps_its_way_round_unless_the_other_is_markedly_cheaper():
    for hysteresis, by, keeps in ((0.0, 15, False), (0.3, 15, True), (0.3, 200, False)):
        nav, pose = _post_on_the_line(hysteresis)
        first = _side(nav.path)
        _dearer(nav.costmap, first, by)
        fresh = plan(nav.costmap, pose[:2], (3.0, 5.2))
        assert _side(fresh.points) == -first      # the planner alone goes the other way now
        nav.update(pose, (0.0, 0.0), 1.0)         # a replan, due at 1 Hz
        # Without hysteresis the robot turns back at every such replan (as it did in front
        # of the arena's rubble_1); with it, it keeps its way round unless the other is
        # more than 30% cheaper.
        assert _side(nav.path) == (first if keeps else -first), (hysteresis, by)


def test_the_kept_way_round_is_replanned_within_it_and_left_when_blocked():
    nav, pose = _post_on_the_line(0.3)
    first = _side(nav.path)
    _dearer(nav.costmap, first, 15)
    nav.update(pose, (0.0, 0.0), 1.0)
    kept = global_planner.plan_along(nav.costmap, pose[:2], (3.0, 5.2), nav.path, 1.0)
    assert kept.ok and _side(kept.points) == first and nav.path == kept.points
    # The kept way round walled off: the other is taken at the next replan.
    nav.costmap.costs[55:65, (slice(20, 55) if first < 0 else slice(65, 100))] = LETHAL
    nav.update(pose, (0.0, 0.0), 2.0)
    assert _side(nav.path) == -first


def test_plan_along_a_path_is_the_plan_when_the_band_holds_the_best_one():
    costmap = random_costmap(3)
    best = plan(costmap, (0.5, 0.5), (5.5, 5.5), coarse_factor=1)
    along = global_planner.plan_along(costmap, (0.5, 0.5), (5.5, 5.5), best.points, 0.5)
    assert along.ok and along.cost == pytest.approx(best.cost, rel=1e-9)
    assert global_planner.plan_along(costmap, (0.5, 0.5), (5.5, 5.5), [(99.0, 99.0)],
                                     0.5).reason == "the path to keep is off the grid"
