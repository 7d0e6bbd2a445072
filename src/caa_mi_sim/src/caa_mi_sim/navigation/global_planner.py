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
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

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


def _corridor(costs, start, goal, factor, corridor_cells, cost_factor, pool=np.minimum):
    """The fine cells within ``corridor_cells`` coarse cells of the coarse plan, or None.

    Each coarse cell costs what ``pool`` makes of its fine cells' costs: the minimum (as
    cheap as its cheapest cell, so the coarse plan misses no passage, but may lead through
    one the fine grid blocks) or the maximum (passable only where all its cells are, so the
    corridor holds a fine path wherever the coarse plan found one)."""
    rows, cols = costs.shape[0] // factor * factor, costs.shape[1] // factor * factor
    if rows < factor * 4 or cols < factor * 4:
        return None
    # Crossing costs grow with the uint8 costs, so pooling those carries over. Reducing the
    # factor x factor strided views is numpy's fast path (a reduction over two axes of one
    # reshaped array is several times slower).
    pooled = pool.reduce([costs[i:rows:factor, j:cols:factor]
                          for i in range(factor) for j in range(factor)])
    coarse = traversal_costs(pooled, cost_factor)
    cs = (min(start[0] // factor, coarse.shape[0] - 1), min(start[1] // factor,
                                                            coarse.shape[1] - 1))
    cg = (min(goal[0] // factor, coarse.shape[0] - 1), min(goal[1] // factor,
                                                           coarse.shape[1] - 1))
    coarse[cs] = coarse[cg] = 1.0
    mcp = MCP_Geometric(coarse, fully_connected=True)
    cumulative, _ = mcp.find_costs([cs], [cg])
    if not math.isfinite(cumulative[cg]):
        return None
    route = np.array(mcp.traceback(cg))
    band = np.zeros(coarse.shape, dtype=bool)
    band[route[:, 0], route[:, 1]] = True
    band = ndimage.maximum_filter(band, size=2 * corridor_cells + 1)
    mask = np.zeros(costs.shape, dtype=bool)
    mask[:rows, :cols] = np.repeat(np.repeat(band, factor, axis=0), factor, axis=1)
    mask[start] = mask[goal] = True
    return mask


def _search(costs, start, goal, cost_factor, mask=None):
    """The cheapest route from ``start`` to ``goal`` cells over ``costs`` (only the cells of
    ``mask`` when given): (total cost, route cells or None)."""
    r0, r1, c0, c1 = 0, costs.shape[0], 0, costs.shape[1]
    if mask is not None:  # MCP's set-up is linear in its array: give it the mask's box only
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    cells = traversal_costs(costs[r0:r1, c0:c1], cost_factor)
    if mask is not None:
        cells[~mask[r0:r1, c0:c1]] = np.inf
    start, goal = (start[0] - r0, start[1] - c0), (goal[0] - r0, goal[1] - c0)
    cells[start] = 1.0  # leave the start even when it is inflated
    mcp = MCP_Geometric(cells, fully_connected=True)
    cumulative, _ = mcp.find_costs([start], [goal])
    total = float(cumulative[goal])
    if not math.isfinite(total):
        return total, None
    return total, np.array(mcp.traceback(goal)) + (r0, c0)


def plan(costmap, start, goal, cost_factor=3.0, corridor_width=1.0, coarse_factor=3):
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
    total, route = math.inf, None
    if coarse_factor > 1:
        corridor_cells = max(1, int(round(corridor_width / (costmap.resolution * coarse_factor))))
        # The optimistic corridor first; where the fine grid blocks it (phantom obstacles
        # of laser noise, a gap the coarse cells overstate), the pessimistic one, which
        # avoids every coarse cell holding an obstacle; the whole grid last.
        for pool in (np.minimum, np.maximum):
            mask = _corridor(costmap.costs, start_cell, goal_cell, coarse_factor,
                             corridor_cells, cost_factor, pool)
            if mask is not None:
                total, route = _search(costmap.costs, start_cell, goal_cell, cost_factor, mask)
            if route is not None:
                break
    if route is None:
        total, route = _search(costmap.costs, start_cell, goal_cell, cost_factor)
    if route is None:
        return PlanResult([], math.inf, no_path)
    xs, ys = costmap.cell_to_world(route[:, 0], route[:, 1])
    points = list(zip(xs.tolist(), ys.tolist()))
    points[-1] = (float(goal[0]), float(goal[1]))
    return PlanResult(points, total * costmap.resolution)
