"""Local planner in the dynamic-window style of base_local_planner's DWA.

Each cycle samples (v, w) pairs reachable within one controller period under the
acceleration limits, rolls each out for sim_time, rejects those that pass through lethal
or inscribed cells, and scores the rest as DWA does: path_distance_bias x distance to the
global path + goal_distance_bias x distance to the local goal (both at a point
forward_point_distance ahead of the trajectory's end, in cells) + occdist_scale x the
highest cost along the way.
"""
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from caa_mi.validation import require_positive
from caa_mi_sim.grid import inside, world_to_cells
from caa_mi_sim.navigation.costmap import INSCRIBED, LETHAL, NO_INFORMATION


@dataclass
class LocalPlannerParameters:
    """DWA parameters: the lab's DWAPlannerROS values (uob-erl/husky's planner.yaml), and
    DWA's default scoring biases, which the lab keeps."""

    max_vel_x: float = 0.5
    min_vel_x: float = 0.0
    min_trans_vel: float = 0.1     # |v| below this is a rotation in place...
    min_rot_vel: float = 0.2       # ...which must turn at least this fast
    max_rot_vel: float = 0.9
    acc_lim_x: float = 2.5
    acc_lim_theta: float = 3.2     # DWA's acc_lim_th
    sim_time: float = 2.0
    sim_granularity: float = 0.025  # s between rollout points
    vx_samples: int = 6
    vth_samples: int = 20          # DWA's vtheta_samples
    path_distance_bias: float = 32.0
    goal_distance_bias: float = 24.0
    occdist_scale: float = 0.01
    forward_point_distance: float = 0.325
    local_goal_distance: float = 2.5  # how far along the path the local goal lies (m)
    footprint_length: float = 0.99    # m, the Husky's rectangle, checked along every rollout
    footprint_width: float = 0.67
    footprint_padding: float = 0.05

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("max_vel_x", "max_rot_vel", "acc_lim_x", "acc_lim_theta",
                                "sim_time", "sim_granularity", "local_goal_distance",
                                "footprint_length", "footprint_width"))
        if self.vx_samples < 1 or self.vth_samples < 1:
            raise ValueError("parameters vx_samples and vth_samples must be >= 1")
        if self.min_vel_x > self.max_vel_x:
            raise ValueError("parameter min_vel_x must be <= max_vel_x")
        return self


class Rollouts(NamedTuple):
    """The sampled trajectories of one cycle: velocities (n,), rollout points, headings and
    their cells (n, steps), and each trajectory's score (inf: its centre line collides)."""

    v: np.ndarray
    w: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    th: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    score: np.ndarray


class LocalPlanner:
    """Chooses (v, w) each controller cycle to follow a global path."""

    def __init__(self, parameters=None):
        self.p = (parameters or LocalPlannerParameters()).validate()
        self._path = None
        self._path_cells = None
        # The footprint's outline in base_link, every 10 cm: the corners swing wider than
        # the inscribed circle when the robot turns beside an obstacle.
        half_l = self.p.footprint_length / 2 + self.p.footprint_padding
        half_w = self.p.footprint_width / 2 + self.p.footprint_padding
        corners = np.array([(half_l, half_w), (-half_l, half_w), (-half_l, -half_w),
                            (half_l, -half_w), (half_l, half_w)])
        outline = []
        for a, b in zip(corners[:-1], corners[1:]):
            steps = max(1, int(math.ceil(np.hypot(*(b - a)) / 0.1)))
            outline += [a + (b - a) * k / steps for k in range(steps)]
        self._outline = np.array(outline)
        self._reach = float(np.hypot(self._outline[:, 0], self._outline[:, 1]).max())

    def set_path(self, costmap, points):
        """Follow ``points`` (map-frame (x, y)) from now on."""
        self._path = np.asarray(points, dtype=float)
        rows, cols = world_to_cells(self._path[:, 0], self._path[:, 1], costmap.origin,
                                    costmap.resolution)
        ok = inside(rows, cols, costmap.shape)
        # The distance from a cell to the path's nearest cell, in cells, asked of a few
        # hundred cells a cycle: a k-d tree of the path's cells, not a transform of the grid.
        cells = np.column_stack([rows[ok], cols[ok]])
        self._path_cells = cKDTree(cells) if len(cells) else None

    def path_distance(self, rows, cols):
        """Distance (cells) from each cell (rows, cols) to the nearest cell of the path; 0
        when no path cell lies on the grid."""
        if self._path_cells is None:
            return np.zeros(np.shape(rows))
        distance, _ = self._path_cells.query(np.column_stack([rows, cols]))
        return distance

    def local_goal(self, pose):
        """The path point local_goal_distance along the path from the point nearest ``pose``."""
        path = self._path
        nearest = int(np.argmin(np.hypot(path[:, 0] - pose[0], path[:, 1] - pose[1])))
        steps = np.hypot(np.diff(path[nearest:, 0]), np.diff(path[nearest:, 1]))
        along = np.concatenate([[0.0], np.cumsum(steps)])
        index = nearest + int(np.searchsorted(along, self.p.local_goal_distance))
        return path[min(index, len(path) - 1)], nearest

    def _footprint_hits(self, costmap, xs, ys, th, rows, cols):
        """Per trajectory: does the footprint outline touch a lethal cell at any step?
        (rows, cols): the cells of the rollout points (xs, ys)."""
        # A pose whose cell lies farther from every lethal cell than the outline reaches
        # (plus a cell's half diagonal for the pose and for the outline point each) cannot
        # touch one: only the others are checked point by point.
        near = costmap.exact_distance
        reach = self._reach + math.sqrt(2) * costmap.resolution + 1e-6  # float32 distances
        candidate = ~inside(rows, cols, costmap.shape)
        on_grid = ~candidate
        if reach <= near:
            candidate[on_grid] = costmap.lethal_distance[rows[on_grid], cols[on_grid]] <= reach
        else:  # the distances are not exact that far out: check every pose
            candidate[:] = True
        trajectory, step = np.nonzero(candidate)
        hits = np.zeros(xs.shape[0], dtype=bool)
        if trajectory.size == 0:
            return hits
        c, s = np.cos(th[trajectory, step])[:, None], np.sin(th[trajectory, step])[:, None]
        ox, oy = self._outline[:, 0], self._outline[:, 1]
        px = xs[trajectory, step][:, None] + c * ox - s * oy
        py = ys[trajectory, step][:, None] + s * ox + c * oy
        p_rows, p_cols = world_to_cells(px, py, costmap.origin, costmap.resolution)
        within = inside(p_rows, p_cols, costmap.shape)
        lethal = np.zeros(p_rows.shape, dtype=bool)
        lethal[within] = costmap.costs[p_rows[within], p_cols[within]] == LETHAL
        hits[trajectory[lethal.any(axis=1)]] = True
        return hits

    def rollouts(self, costmap, pose, velocity, period):
        """Every sampled trajectory, scored: a :class:`Rollouts`, its score inf where the
        centre line crosses a lethal or inscribed cell (footprints not yet checked); None
        when no (v, w) sample is allowed."""
        p = self.p
        x0, y0, th0 = pose
        v0, w0 = velocity
        vs = np.linspace(max(p.min_vel_x, v0 - p.acc_lim_x * period),
                         min(p.max_vel_x, v0 + p.acc_lim_x * period), p.vx_samples)
        ws = np.linspace(max(-p.max_rot_vel, w0 - p.acc_lim_theta * period),
                         min(p.max_rot_vel, w0 + p.acc_lim_theta * period), p.vth_samples)
        v, w = (a.ravel() for a in np.meshgrid(np.append(vs, 0.0), ws))
        # Slow translation counts as rotating in place, which must turn fast enough.
        rotating = np.abs(v) < p.min_trans_vel
        keep = ~rotating | ((np.abs(w) >= p.min_rot_vel) & (v == 0.0))
        v, w = v[keep], w[keep]
        if v.size == 0:
            return None
        t = np.arange(1, int(round(p.sim_time / p.sim_granularity)) + 1) * p.sim_granularity
        th = th0 + w[:, None] * t[None, :]
        straight = np.abs(w) < 1e-6
        w_safe = np.where(straight, 1.0, w)[:, None]
        xs = np.where(straight[:, None], x0 + v[:, None] * t * math.cos(th0),
                      x0 + v[:, None] / w_safe * (np.sin(th) - math.sin(th0)))
        ys = np.where(straight[:, None], y0 + v[:, None] * t * math.sin(th0),
                      y0 - v[:, None] / w_safe * (np.cos(th) - math.cos(th0)))
        rows, cols = world_to_cells(xs, ys, costmap.origin, costmap.resolution)
        within = inside(rows, cols, costmap.shape)
        costs = np.full(rows.shape, NO_INFORMATION, dtype=np.int32)
        costs[within] = costmap.costs[rows[within], cols[within]]
        start_cost = costmap.cost_at(x0, y0) or 0
        # A robot already in an inflated cell may drive out of it, never deeper into lethal.
        blocked = (costs >= INSCRIBED) & ~((costs == INSCRIBED) & (start_cost >= INSCRIBED))
        valid = ~blocked.any(axis=1)
        score = np.full(v.shape, np.inf)
        if not valid.any():
            return Rollouts(v, w, xs, ys, th, rows, cols, score)
        goal, _ = self.local_goal((x0, y0))
        # Scoring a point ahead aligns the robot with the path; near the end of the path it
        # would stop the robot short of the goal, so the trajectory's end is scored there.
        end = self._path[-1]
        ahead = p.forward_point_distance if math.hypot(end[0] - x0, end[1] - y0) > 1.0 else 0.0
        fx = xs[:, -1] + ahead * np.cos(th[:, -1])
        fy = ys[:, -1] + ahead * np.sin(th[:, -1])
        f_rows, f_cols = world_to_cells(fx, fy, costmap.origin, costmap.resolution)
        f_rows = np.clip(f_rows, 0, costmap.shape[0] - 1)
        f_cols = np.clip(f_cols, 0, costmap.shape[1] - 1)
        path_cost = self.path_distance(f_rows, f_cols)
        goal_cost = np.hypot(fx - goal[0], fy - goal[1]) / costmap.resolution
        score[valid] = (p.path_distance_bias * path_cost + p.goal_distance_bias * goal_cost
                        + p.occdist_scale * costs.max(axis=1))[valid]
        return Rollouts(v, w, xs, ys, th, rows, cols, score)

    def compute(self, costmap, pose, velocity, period):
        """Return (v, w) for the next ``period`` s: the best-scored trajectory whose
        footprint touches no lethal cell, or None when every trajectory collides."""
        r = self.rollouts(costmap, pose, velocity, period)
        if r is None:
            return None
        # Footprints are checked in order of score, a batch at a time, so most cycles check
        # a handful, not all. A stable sort keeps argmin's choice among equal scores: the
        # lowest index.
        order = np.flatnonzero(np.isfinite(r.score))
        order = order[np.argsort(r.score[order], kind="stable")]
        batch = 8
        while order.size:
            head, order = order[:batch], order[batch:]
            hits = self._footprint_hits(costmap, r.xs[head], r.ys[head], r.th[head],
                                        r.rows[head], r.cols[head])
            if not hits.all():
                best = int(head[np.argmax(~hits)])
                return float(r.v[best]), float(r.w[best])
            batch *= 4
        return None
