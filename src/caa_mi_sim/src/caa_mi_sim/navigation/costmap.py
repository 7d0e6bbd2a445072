"""A costmap as costmap_2d builds one: static layer, obstacle layer from the laser, inflation.

Costs follow costmap_2d: 254 lethal, 253 inscribed (the robot's centre there means a
collision), 252 * exp(-cost_scaling_factor * (d - inscribed_radius)) out to
inflation_radius, 0 free, 255 unknown. Laser beams mark their end points within
obstacle_range and clear the cells they pass through within raytrace_range (one a cell
along the beam's major axis, as Bresenham's line takes them); NaN, -inf
and out-of-range beams mark nothing, +inf (no return) clears along the whole raytrace range.
"""
import copy
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from caa_mi.validation import require_positive
from caa_mi_sim.grid import world_to_cells

LETHAL = 254
INSCRIBED = 253
FREE = 0
NO_INFORMATION = 255
MAX_INFLATED = 252   # the highest cost of a cell outside the inscribed radius
OCCUPIED_THRESHOLD = 65  # map_server's occupied_thresh 0.65: map values from this are lethal


@dataclass
class CostmapParameters:
    """costmap_2d's parameters, with the original Husky setup's values."""

    inflation_radius: float = 0.7
    cost_scaling_factor: float = 5.0
    inscribed_radius: float = 0.4        # half the Husky's width plus a margin
    obstacle_range: float = 2.5
    raytrace_range: float = 3.0
    track_unknown_space: bool = False    # unknown map cells are free for planning
    obstacle_layer: bool = True          # false: the map alone, inflated; no scan taken

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("inflation_radius", "cost_scaling_factor", "inscribed_radius",
                     "obstacle_range", "raytrace_range"))
        if self.inflation_radius < self.inscribed_radius:
            raise ValueError("parameter inflation_radius must be >= inscribed_radius")
        return self


class Costmap:
    """Static map plus laser obstacles, inflated; ``costs`` is uint8, row 0 at origin y.
    ``lethal_distance`` is each cell's distance (m, float32) to the nearest lethal cell,
    exact wherever that distance is at most ``exact_distance`` (m, a little over the
    inflation radius), and above it elsewhere: updates recompute it near changed cells
    only."""

    def __init__(self, static_cells, resolution, origin, parameters=None):
        self.p = (parameters or CostmapParameters()).validate()
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        static = np.asarray(static_cells)
        self.static_lethal = static >= OCCUPIED_THRESHOLD
        self.unknown = static < 0
        self.obstacles = np.zeros(static.shape, dtype=bool)
        self.shape = static.shape
        self._margin = int(math.ceil(self.p.inflation_radius / self.resolution)) + 1  # cells
        self.exact_distance = self._margin * self.resolution
        self.update_inflation()

    def world_to_cell(self, x, y):
        """(row, col) of a map-frame point; may be outside the grid."""
        return world_to_cells(x, y, self.origin, self.resolution)

    def cell_to_world(self, row, col):
        """Map-frame centre of a cell (arrays welcome)."""
        return (self.origin[0] + (np.asarray(col) + 0.5) * self.resolution,
                self.origin[1] + (np.asarray(row) + 0.5) * self.resolution)

    def inside(self, row, col):
        """True when (row, col) is a cell of the grid."""
        return 0 <= row < self.shape[0] and 0 <= col < self.shape[1]

    def snapshot(self):
        """A copy whose costs stay as they are now, for planning while this one updates."""
        frozen = copy.copy(self)
        frozen.costs = self.costs.copy()
        frozen.lethal_distance = self.lethal_distance.copy()
        frozen.obstacles = self.obstacles.copy()
        return frozen

    def clear_obstacles(self):
        """Forget every laser obstacle (~clear_costmaps)."""
        self.obstacles[:] = False
        self.update_inflation()

    def update_from_scan(self, origin_xy, angles, ranges, range_min, range_max):
        """Mark and clear with one scan taken at ``origin_xy`` (map frame); angles in map frame."""
        ox, oy = origin_xy
        radius = max(self.p.raytrace_range, self.p.obstacle_range)
        reach = self._cells_around(ox, oy, radius)
        before = self.obstacles[reach].copy()
        ranges = np.asarray(ranges, dtype=float)
        angles = np.asarray(angles, dtype=float)
        valid = ~np.isnan(ranges) & (ranges != -np.inf)
        no_return = valid & ((ranges == np.inf) | (ranges > range_max))
        hit = valid & ~no_return & (ranges >= range_min)
        clear_to = np.where(no_return, self.p.raytrace_range,
                            np.minimum(np.where(hit, ranges, 0.0), self.p.raytrace_range))
        # Clear the cells a beam passes through before its end point, one for each cell it
        # crosses along its major axis (the one it crosses faster), as Bresenham's line
        # visits them. The cells are world_to_cells' own arithmetic, step for step, done in
        # place on one array per axis: a third faster, and the same cells.
        sines, cosines = np.sin(angles), np.cos(angles)
        major = np.maximum(np.abs(sines), np.abs(cosines))
        steps = np.multiply.outer(self.resolution / major,
                                  np.arange(float(math.ceil(self.p.raytrace_range
                                                            / self.resolution))))
        along = steps < (clear_to[:, None] - self.resolution)
        cells = []
        for trig, start, origin in ((sines, oy, self.origin[1]), (cosines, ox, self.origin[0])):
            values = trig[:, None] * steps
            values += start
            values -= origin
            values /= self.resolution
            cells.append(np.floor(values, out=values))
        if self._reaches_within(reach, radius):
            # Every cell cleared lies on the grid: one flat index, selected once.
            cells[0] *= self.shape[1]
            cells[0] += cells[1]
            self.obstacles.reshape(-1)[cells[0][along].astype(int)] = False
        else:
            self._set_cells(cells[0][along].astype(int), cells[1][along].astype(int), False)
        mark = hit & (ranges <= self.p.obstacle_range)
        self._set(ox + cosines[mark] * ranges[mark], oy + sines[mark] * ranges[mark], True)
        # Inflate again only around the cells whose lethal state changed: most scans
        # re-mark what the last one marked, and a laser obstacle on a mapped one is no change.
        changed = (before != self.obstacles[reach]) & ~self.static_lethal[reach]
        if changed.any():
            rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
            r0, c0 = reach[0].start, reach[1].start
            self.update_inflation((slice(r0 + rows[0], r0 + rows[-1] + 1),
                                   slice(c0 + cols[0], c0 + cols[-1] + 1)))

    def _set(self, xs, ys, value):
        self._set_cells(*world_to_cells(xs, ys, self.origin, self.resolution), value)

    def _set_cells(self, rows, cols, value):
        if rows.size == 0:
            return
        height, width = self.shape
        # Most scans lie wholly on the grid: then no mask, and one flat index, not two.
        if rows.min() < 0 or rows.max() >= height or cols.min() < 0 or cols.max() >= width:
            ok = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
            rows, cols = rows[ok], cols[ok]
        self.obstacles.reshape(-1)[rows * width + cols] = value

    def _cells_within(self, radius):
        """Cells either side of a point's own that hold every point within ``radius`` m."""
        return int(math.ceil(radius / self.resolution)) + 1

    def _reaches_within(self, reach, radius):
        """Whether ``reach`` (:meth:`_cells_around` of ``radius`` m) was not clipped by the
        grid's edges: then every point within ``radius`` of its centre lies on the grid."""
        n = self._cells_within(radius)
        return (reach[0].stop - reach[0].start == reach[1].stop - reach[1].start == 2 * n + 1)

    def _cells_around(self, x, y, radius):
        """(row slice, col slice) of the cells within ``radius`` of (x, y), clipped."""
        row, col = self.world_to_cell(x, y)
        n = self._cells_within(radius)
        return (slice(max(0, row - n), min(self.shape[0], row + n + 1)),
                slice(max(0, col - n), min(self.shape[1], col + n + 1)))

    def update_inflation(self, changed=None):
        """Recompute ``costs`` from the layers (a Euclidean distance transform).

        changed: (row slice, col slice) holding every cell whose lethal state changed, or
        None for the whole grid. A cell's cost depends only on lethal cells within the
        inflation radius, so costs are recomputed within one radius of ``changed``, from a
        distance transform over two radii: exactly the whole-grid result, on a few percent
        of the cells for one scan.
        """
        if changed is None:
            self.costs, self.lethal_distance = self._inflate(self.static_lethal | self.obstacles,
                                                             self.unknown)
            return
        margin = self._margin
        rows, cols = changed

        def grow(part, by, size):
            return slice(max(0, part.start - by), min(size, part.stop + by))

        inner = (grow(rows, margin, self.shape[0]), grow(cols, margin, self.shape[1]))
        outer = (grow(rows, 2 * margin, self.shape[0]), grow(cols, 2 * margin, self.shape[1]))
        costs, distance = self._inflate(self.static_lethal[outer] | self.obstacles[outer],
                                        self.unknown[outer])
        offset = (slice(inner[0].start - outer[0].start, inner[0].stop - outer[0].start),
                  slice(inner[1].start - outer[1].start, inner[1].stop - outer[1].start))
        self.costs[inner] = costs[offset]
        self.lethal_distance[inner] = distance[offset]

    def _inflate(self, lethal, unknown):
        """Costs of a grid (or window) with these lethal and unknown cells, and each cell's
        distance to the nearest lethal one (m)."""
        shape = lethal.shape
        if not lethal.any():  # no obstacle within reach: the transform would be undefined
            distance = np.full(shape, np.inf)
        else:
            distance = ndimage.distance_transform_edt(~lethal) * self.resolution
        costs = np.zeros(shape, dtype=np.uint8)
        ring = (distance > self.p.inscribed_radius) & (distance <= self.p.inflation_radius)
        costs[ring] = (MAX_INFLATED * np.exp(-self.p.cost_scaling_factor
                                    * (distance[ring] - self.p.inscribed_radius))).astype(np.uint8)
        costs[distance <= self.p.inscribed_radius] = INSCRIBED
        costs[lethal] = LETHAL
        if self.p.track_unknown_space:
            costs[unknown & ~lethal] = NO_INFORMATION
        return costs, distance.astype(np.float32)

    def cost_at(self, x, y):
        """Cost of the cell at a map-frame point; None outside the grid."""
        row, col = self.world_to_cell(x, y)
        return int(self.costs[row, col]) if self.inside(row, col) else None
