"""Global planner: the cheapest 8-connected path over the inflated costmap.

Each cell costs 1 + neutral_cost_factor * cost / 252 to cross (free cells 1, cells near
obstacles more); lethal and inscribed cells, and unknown ones when tracked, cannot be
crossed. scikit-image's minimum-cost-path (MCP_Geometric: the mean of two cells' costs
times the step length) finds the path, as NavFn's Dijkstra does on move_base's costmap.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
from skimage.graph import MCP_Geometric

from caa_mi_sim.navigation.costmap import INSCRIBED


@dataclass
class PlanResult:
    """A plan: map-frame points from start to goal, or why there is none."""

    points: List[Tuple[float, float]]
    cost: float
    reason: Optional[str] = None

    @property
    def ok(self):
        """True when a path was found."""
        return self.reason is None


def traversal_costs(costs, cost_factor=3.0):
    """Per-cell crossing cost for MCP: inf where the robot cannot be."""
    cell = 1.0 + cost_factor * costs.astype(np.float64) / 252.0
    cell[costs >= INSCRIBED] = np.inf
    return cell


def plan(costmap, start, goal, cost_factor=3.0):
    """Plan from ``start`` to ``goal`` (map-frame (x, y)) over ``costmap``.

    Reasons for no plan: the goal outside the map, the goal in an obstacle, no path.
    A start in an inflated cell is allowed (the robot may stand close to a wall).
    """
    s_row, s_col = costmap.world_to_cell(*start)
    g_row, g_col = costmap.world_to_cell(*goal)
    if not costmap.inside(g_row, g_col):
        return PlanResult([], math.inf, "the goal (%.2f, %.2f) is outside the map" % goal)
    if not costmap.inside(s_row, s_col):
        return PlanResult([], math.inf, "the robot (%.2f, %.2f) is outside the map" % start)
    if costmap.costs[g_row, g_col] >= INSCRIBED:
        return PlanResult([], math.inf, "the goal (%.2f, %.2f) is in an obstacle" % goal)
    cells = traversal_costs(costmap.costs, cost_factor)
    cells[s_row, s_col] = 1.0  # leave the start even when it is inflated
    mcp = MCP_Geometric(cells, fully_connected=True)
    cumulative, _ = mcp.find_costs([(s_row, s_col)], [(g_row, g_col)])
    total = float(cumulative[g_row, g_col])
    if not math.isfinite(total):
        return PlanResult([], math.inf, "no path from (%.2f, %.2f) to the goal (%.2f, %.2f)"
                          % (start + goal))
    route = np.array(mcp.traceback((g_row, g_col)))
    xs, ys = costmap.cell_to_world(route[:, 0], route[:, 1])
    points = list(zip(xs.tolist(), ys.tolist()))
    points[-1] = (float(goal[0]), float(goal[1]))
    return PlanResult(points, total * costmap.resolution)
