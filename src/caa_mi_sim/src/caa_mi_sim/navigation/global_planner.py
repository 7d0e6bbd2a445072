"""Global planner: the cheapest 8-connected path over the inflated costmap.

Each cell costs 1 + neutral_cost_factor * cost / 252 to cross (free cells 1, cells near
obstacles more); lethal and inscribed cells, and unknown ones when tracked, cannot be
crossed. scikit-image's minimum-cost-path (MCP_Geometric: the mean of two cells' costs
times the step length) finds the path, as NavFn's Dijkstra does on move_base's costmap.

A search of the whole 480 x 480 arena takes about 75 ms here, so the planner first plans
on a grid coarsened 3 x 3 (each coarse cell as cheap as its cheapest fine cell, so the
coarse plan never misses a passage), then searches the fine grid only within
corridor_width of that plan. When that corridor holds no path, it tries the corridor of a
pessimistic coarse plan (each coarse cell as dear as its dearest fine cell), and only then
the whole fine grid. The tests hold its costs against scipy's Dijkstra on the full graph.

Each search runs from the goal, as NavFn's potential does, and covers its whole window, so
that with a :class:`PlanCache` a replan towards the same goal over the same costs (move_base
replans every second) is a traceback from the new start, not a search: always for the
expert, whose map does not change, and for the coarse plan of the robot's navigation while
the same coarse cells stay passable.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from caa_mi_sim.grid import inside
from caa_mi_sim.navigation.costmap import INSCRIBED, MAX_INFLATED


@dataclass
class PlanResult:
    """A plan: map-frame points from start to goal, or why there is none."""

    points: List[Tuple[float, float]]
    cost: float
    reason: Optional[str] = None
    goal_invalid: bool = False  # the goal itself is outside the map or in an obstacle

    @property
    def ok(self):
        """True when a path was found."""
        return self.reason is None


def traversal_costs(costs, cost_factor=3.0):
    """Per-cell crossing cost for MCP: inf where the robot cannot be."""
    cell = 1.0 + cost_factor * costs.astype(np.float64) / MAX_INFLATED
    cell[costs >= INSCRIBED] = np.inf
    return cell


#: The 8 neighbours of a cell: (row step, column step, step length in cells).
_NEIGHBOURS = [(dr, dc, math.hypot(dr, dc)) for dr in (-1, 0, 1) for dc in (-1, 0, 1)
               if dr or dc]


class CostToGo:
    """The cheapest cost from the cells of a window to one goal cell (Dijkstra from the goal,
    as NavFn propagates its potential): a route is then a traceback. A complete field covers
    every cell, so it serves any start; a partial one stops at its own start, which is
    cheaper when the costs will have changed by the next plan."""

    def __init__(self, cells, goal, offset=(0, 0), start=None):
        """cells: crossing costs of the window (inf: impassable), changed in place; goal: its
        cell in the window; offset: the window's first (row, col) on the grid; start: the
        grid cell a partial field serves, or None for a complete one."""
        self.cells = cells
        self.offset = offset
        self.complete = start is None
        self._goal = tuple(goal)
        ends = None
        if start is not None:
            self._start = (start[0] - offset[0], start[1] - offset[1])
            cells[self._start] = 1.0  # leave the start even when it is inflated
            ends = [self._start]
        self._mcp = MCP_Geometric(cells, fully_connected=True)
        self.cumulative, _ = self._mcp.find_costs([self._goal], ends)

    def route(self, start):
        """(total cost, route cells (grid (row, col), start to goal)) from a start cell of the
        grid, or (inf, None). The start itself costs 1 to leave, whatever its own cost: the
        robot may stand in an inflated cell."""
        r, c = start[0] - self.offset[0], start[1] - self.offset[1]
        rows, cols = self.cells.shape
        if not (0 <= r < rows and 0 <= c < cols):
            return math.inf, None
        if (r, c) == self._goal:
            return 0.0, np.array([start])
        if not self.complete:
            if (r, c) != self._start:
                raise ValueError("a partial field serves its own start only")
            total = float(self.cumulative[r, c])
            if not math.isfinite(total):
                return math.inf, None
            return total, np.array(self._mcp.traceback((r, c)))[::-1] + self.offset
        # The first step by hand (the mean of 1 and the neighbour's cost, times its length),
        # then the traceback of the neighbour it reaches: exactly the search from the start
        # with the start's cost set to 1.
        best, via = math.inf, None
        for dr, dc, length in _NEIGHBOURS:
            n = (r + dr, c + dc)
            if 0 <= n[0] < rows and 0 <= n[1] < cols and math.isfinite(self.cumulative[n]):
                total = self.cumulative[n] + (1.0 + self.cells[n]) / 2 * length
                if total < best:
                    best, via = total, n
        if via is None:
            return math.inf, None
        tail = np.array(self._mcp.traceback(via))[::-1] + self.offset
        return float(best), np.vstack([[start], tail])


class PlanCache:
    """What a planner keeps between plans: the costs it last planned over and the fields it
    last searched. Costs the same as at the last plan are taken to be steady: the search
    then covers its whole window, and the next plan towards that goal over those costs
    (move_base replans every second) is a traceback from its start, not a search. Costs
    that changed get the cheaper search that stops at the start. The coarse plan's field
    is kept while the same coarse cells are passable. One per planner and thread."""

    def __init__(self):
        self.costs = None   # the costs of the last plan
        self.passable = {}  # pool: the passable coarse cells of the last plan
        self.coarse = {}    # pool: (key, passable coarse cells, complete coarse CostToGo)
        self.fine = None    # (key, costs, cells searched, complete CostToGo)


def _steady(last, now):
    return last is not None and last.shape == now.shape and np.array_equal(last, now)


def _coarse_field(costs, start, goal, factor, cost_factor, pool, cache):
    """The goal-rooted field over the coarse grid whose cells cost what ``pool`` makes of
    their fine cells' costs, for the coarse cell of ``start``; None when the grid is too
    small to coarsen."""
    rows, cols = costs.shape[0] // factor * factor, costs.shape[1] // factor * factor
    if rows < factor * 4 or cols < factor * 4:
        return None, None
    # Crossing costs grow with the uint8 costs, so pooling those carries over. Reducing the
    # factor x factor strided views is numpy's fast path (a reduction over two axes of one
    # reshaped array is several times slower).
    pooled = pool.reduce([costs[i:rows:factor, j:cols:factor]
                          for i in range(factor) for j in range(factor)])
    cs, cg = ((min(cell[0] // factor, pooled.shape[0] - 1),
               min(cell[1] // factor, pooled.shape[1] - 1)) for cell in (start, goal))
    key = (cg, factor, cost_factor)
    steady = False
    if cache is not None:
        # The coarse plan only places the corridor: a field is reused while the same coarse
        # cells are passable, whatever their inflation costs (which a moving robot's scans
        # change each cycle).
        passable = pooled < INSCRIBED
        cached = cache.coarse.get(pool)
        if cached is not None and cached[0] == key and np.array_equal(cached[1], passable):
            return cached[2], cs
        steady = _steady(cache.passable.get(pool), passable)
        cache.passable[pool] = passable
    coarse = traversal_costs(pooled, cost_factor)
    coarse[cg] = 1.0
    field = CostToGo(coarse, cg, start=None if steady else cs)
    if steady:
        cache.coarse[pool] = (key, passable, field)
    return field, cs


def _corridor(costs, start, goal, factor, corridor_cells, cost_factor, pool=np.minimum,
              cache=None):
    """The fine cells within ``corridor_cells`` coarse cells of the coarse plan, or None.

    Each coarse cell costs what ``pool`` makes of its fine cells' costs: the minimum (as
    cheap as its cheapest cell, so the coarse plan misses no passage, but may lead through
    one the fine grid blocks) or the maximum (passable only where all its cells are, so the
    corridor holds a fine path wherever the coarse plan found one)."""
    field, cs = _coarse_field(costs, start, goal, factor, cost_factor, pool, cache)
    if field is None:
        return None
    _, route = field.route(cs)
    if route is None:
        return None
    shape = field.cells.shape
    band = np.zeros(shape, dtype=bool)
    band[route[:, 0], route[:, 1]] = True
    band = ndimage.maximum_filter(band, size=2 * corridor_cells + 1)
    mask = np.zeros(costs.shape, dtype=bool)
    rows, cols = shape[0] * factor, shape[1] * factor
    mask[:rows, :cols] = np.repeat(np.repeat(band, factor, axis=0), factor, axis=1)
    mask[start] = mask[goal] = True
    return mask


def _search(costs, goal, cost_factor, mask=None, start=None):
    """The goal-rooted field over ``costs`` (only the cells of ``mask`` when given): partial,
    for ``start`` alone, when a start is given."""
    r0, r1, c0, c1 = 0, costs.shape[0], 0, costs.shape[1]
    if mask is not None:  # MCP's set-up is linear in its array: give it the mask's box only
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    cells = traversal_costs(costs[r0:r1, c0:c1], cost_factor)
    if mask is not None:
        cells[~mask[r0:r1, c0:c1]] = np.inf
    return CostToGo(cells, (goal[0] - r0, goal[1] - c0), (r0, c0), start)


def _masks(costmap, start, goal, cost_factor, corridor_width, coarse_factor, cache):
    """The cells to search, in turn, until one holds a path: the optimistic corridor, where
    the fine grid blocks it (phantom obstacles of laser noise, a gap the coarse cells
    overstate) the pessimistic one, which avoids every coarse cell holding an obstacle, and
    the whole grid (None) last."""
    if coarse_factor > 1:
        corridor_cells = max(1, int(round(corridor_width / (costmap.resolution * coarse_factor))))
        for pool in (np.minimum, np.maximum):
            mask = _corridor(costmap.costs, start, goal, coarse_factor, corridor_cells,
                             cost_factor, pool, cache)
            if mask is not None:
                yield mask
    yield None


def plan_along(costmap, start, goal, path, width, cost_factor=3.0):
    """The cheapest plan from ``start`` to ``goal`` among the cells within ``width`` m of
    ``path`` (map-frame points): the same way round as ``path``, however its details have
    changed. A PlanResult; no path when that band holds none."""
    s_cell, g_cell = costmap.world_to_cell(*start), costmap.world_to_cell(*goal)
    points = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    rows, cols = costmap.world_to_cell(points[:, 0], points[:, 1])
    on = inside(rows, cols, costmap.shape)
    if not (costmap.inside(*s_cell) and costmap.inside(*g_cell)) or not on.any():
        return PlanResult([], math.inf, "the path to keep is off the grid")
    band = np.zeros(costmap.shape, dtype=bool)
    band[rows[on], cols[on]] = True
    cells = max(1, int(round(width / costmap.resolution)))
    band = ndimage.binary_dilation(band, iterations=cells)
    band[s_cell] = band[g_cell] = True
    total, route = _search(costmap.costs, g_cell, cost_factor, band, s_cell).route(s_cell)
    if route is None:
        return PlanResult([], math.inf, "no path along the path to keep")
    return _result(costmap, route, total, goal)


def _result(costmap, route, total, goal):
    """The PlanResult of a route of cells (start to goal) costing ``total`` in cells: its
    cells' centres, the goal itself last, and the cost in m."""
    xs, ys = costmap.cell_to_world(route[:, 0], route[:, 1])
    points = list(zip(xs.tolist(), ys.tolist()))
    points[-1] = (float(goal[0]), float(goal[1]))
    return PlanResult(points, total * costmap.resolution)


def plan(costmap, start, goal, cost_factor=3.0, corridor_width=1.0, coarse_factor=3,
         cache=None):
    """Plan from ``start`` to ``goal`` (map-frame (x, y)) over ``costmap``.

    coarse_factor 1 searches the whole fine grid at once.

    Reasons for no plan: the goal outside the map, the goal in an obstacle, no path.
    A start in an inflated cell is allowed (the robot may stand close to a wall).
    """
    s_row, s_col = costmap.world_to_cell(*start)
    g_row, g_col = costmap.world_to_cell(*goal)
    if not costmap.inside(g_row, g_col):
        return PlanResult([], math.inf, "the goal (%.2f, %.2f) is outside the map" % goal,
                          goal_invalid=True)
    if not costmap.inside(s_row, s_col):
        return PlanResult([], math.inf, "the robot (%.2f, %.2f) is outside the map" % start)
    if costmap.costs[g_row, g_col] >= INSCRIBED:
        return PlanResult([], math.inf, "the goal (%.2f, %.2f) is in an obstacle" % goal,
                          goal_invalid=True)
    start_cell, goal_cell = (s_row, s_col), (g_row, g_col)
    no_path = "no path from (%.2f, %.2f) to the goal (%.2f, %.2f)" % (start + goal)
    r0, c0 = max(0, s_row - 1), max(0, s_col - 1)
    blocked = costmap.costs[r0:s_row + 2, c0:s_col + 2] >= INSCRIBED
    blocked[s_row - r0, s_col - c0] = True  # the robot's own cell, which it may leave
    if start_cell != goal_cell and blocked.all():
        # Every cell next to the robot's is impassable: no search can leave it (after laser
        # noise this is most plans that fail, and a search of the whole grid each).
        return PlanResult([], math.inf, no_path + ": every cell around the robot is in an "
                          "obstacle")
    key = (goal_cell, cost_factor, corridor_width, coarse_factor)
    total, route, steady = math.inf, None, False
    if cache is not None:
        last = cache.fine
        if last is not None and last[0] == key and last[2][start_cell] \
                and np.array_equal(last[1], costmap.costs):
            # The same goal over the same costs, from a start inside the cells searched last.
            total, route = last[3].route(start_cell)
        steady = _steady(cache.costs, costmap.costs)
        cache.costs = costmap.costs.copy()
    if route is None:
        for mask in _masks(costmap, start_cell, goal_cell, cost_factor, corridor_width,
                           coarse_factor, cache):
            field = _search(costmap.costs, goal_cell, cost_factor, mask,
                            None if steady else start_cell)
            total, route = field.route(start_cell)
            if route is not None:
                if steady:
                    searched = np.ones(costmap.shape, bool) if mask is None else mask
                    cache.fine = (key, cache.costs, searched, field)
                break
    if route is None:
        return PlanResult([], math.inf, no_path)
    return _result(costmap, route, total, goal)
