"""The world file: one YAML that describes an arena, and the maps generated from it.

The simulation, the static map (walls and mapped obstacles only, what the robot's own
navigation knows) and the ground-truth map (everything, for the expert) all come from the
same file, so they cannot drift apart. Maps are read and written in map_server's format
(a YAML file and a PGM image), so a lab's own maps work as well.
"""
import math
import os
from dataclasses import dataclass, field
from typing import List, Tuple

import numpy as np
import yaml

from caa_mi.paths import package_path
from caa_mi.yaml_file import read_yaml_file
from caa_mi_experiment.trial import WaypointsError, parse_waypoints
from caa_mi_sim.grid import inside, world_to_cells

FREE = 0
OCCUPIED = 100
UNKNOWN = -1


class WorldError(ValueError):
    """The world or map file is malformed; the message says where and what to fix."""


@dataclass(frozen=True)
class Box:
    """A box-shaped solid: centre (x, y) on the floor, size (x, y, z), yaw."""

    name: str
    center: Tuple[float, float]
    size: Tuple[float, float, float]
    yaw: float = 0.0
    mapped: bool = True
    kind: str = "obstacle"  # wall, obstacle or box (a cardboard box to count)


@dataclass(frozen=True)
class Waypoint:
    """A named place the operator must visit."""

    name: str
    position: Tuple[float, float]


@dataclass
class World:
    """An arena: its solids, waypoints in visiting order and the robot's start pose."""

    name: str
    bounds: Tuple[float, float, float, float]
    resolution: float
    solids: List[Box] = field(default_factory=list)
    waypoints: List[Waypoint] = field(default_factory=list)
    robot_start: Tuple[float, float, float] = (0.0, 0.0, 0.0)


def _numbers(value, count, where):
    if not isinstance(value, (list, tuple)) or len(value) != count:
        raise WorldError("%s: expected a list of %d numbers, found %r" % (where, count, value))
    try:
        numbers = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise WorldError("%s: expected numbers, found %r" % (where, value)) from None
    if not all(math.isfinite(v) for v in numbers):
        raise WorldError("%s: %r is not finite" % (where, value))
    return numbers


def _positive(value, where):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise WorldError("%s: expected a number, found %r" % (where, value)) from None
    if not (number > 0 and math.isfinite(number)):
        raise WorldError("%s: %r must be a positive number" % (where, value))
    return number


def parse_world(data, source="world"):
    """Build a :class:`World` from parsed YAML ``data``; raise WorldError naming the entry."""
    if not isinstance(data, dict):
        raise WorldError("%s: expected a mapping at the top level" % source)
    try:
        bounds = _numbers(data["bounds"], 4, "%s: bounds" % source)
        resolution = _positive(data.get("resolution", 0.05), "%s: resolution" % source)
        height = _positive(data.get("wall_height", 1.0), "%s: wall_height" % source)
        thickness = _positive(data.get("wall_thickness", 0.2), "%s: wall_thickness" % source)
    except KeyError as missing:
        raise WorldError("%s: missing %s" % (source, missing)) from None
    if bounds[0] >= bounds[2] or bounds[1] >= bounds[3]:
        raise WorldError("%s: bounds must be [min x, min y, max x, max y]" % source)
    world = World(name=str(data.get("name", os.path.basename(source))), bounds=bounds,
                  resolution=resolution)
    for i, wall in enumerate(data.get("walls") or []):
        x1, y1, x2, y2 = _numbers(wall, 4, "%s: walls[%d]" % (source, i))
        length = math.hypot(x2 - x1, y2 - y1)
        if length == 0:
            raise WorldError("%s: walls[%d] has zero length" % (source, i))
        # Extend each wall by half its thickness so that corners close.
        world.solids.append(Box("wall_%d" % i, ((x1 + x2) / 2, (y1 + y2) / 2),
                                (length + thickness, thickness, height),
                                math.atan2(y2 - y1, x2 - x1), True, "wall"))
    for i, entry in enumerate(data.get("obstacles") or []):
        where = "%s: obstacles[%d]" % (source, i)
        if not isinstance(entry, dict):
            raise WorldError("%s: expected a mapping" % where)
        size = _numbers(entry.get("size"), 3, where + ".size")
        if min(size) <= 0:
            raise WorldError("%s.size: every side must be positive" % where)
        world.solids.append(Box(str(entry.get("name", "obstacle_%d" % i)),
                                _numbers(entry.get("center"), 2, where + ".center"), size,
                                float(entry.get("yaw", 0.0)), bool(entry.get("mapped", False))))
    try:
        world.waypoints = [Waypoint(name, (x, y))
                           for name, x, y in parse_waypoints(data.get("waypoints"), source)]
    except WaypointsError as error:
        raise WorldError(str(error)) from None
    names = {w.name for w in world.waypoints}
    for i, entry in enumerate(data.get("boxes") or []):
        where = "%s: boxes[%d]" % (source, i)
        if not isinstance(entry, dict):
            raise WorldError("%s: expected a mapping" % where)
        waypoint = str(entry.get("waypoint", ""))
        if waypoint not in names:
            raise WorldError("%s: unknown waypoint %r" % (where, waypoint))
        edge = _positive(entry.get("size", 0.5), where + ".size")
        world.solids.append(Box("%s:box_%d" % (waypoint, i),
                                _numbers(entry.get("center"), 2, where + ".center"),
                                (edge, edge, edge), float(entry.get("yaw", 0.0)), False, "box"))
    robot = data.get("robot") or {}
    world.robot_start = _numbers(robot.get("start", [0, 0, 0]), 3, "%s: robot.start" % source)
    if not _inside(world, world.robot_start[:2]):
        raise WorldError("%s: robot.start %r is outside the bounds" % (source, world.robot_start))
    for wp in world.waypoints:
        if not _inside(world, wp.position):
            raise WorldError("%s: waypoint %s is outside the bounds" % (source, wp.name))
    return world


def _inside(world, point):
    x0, y0, x1, y1 = world.bounds
    return x0 <= point[0] <= x1 and y0 <= point[1] <= y1


def default_world_path():
    """The arena that ships with the package (worlds/arena.yaml)."""
    return package_path("caa_mi_sim", "worlds/arena.yaml", __file__)


def load_world(path):
    """Load and check a world YAML file."""
    return parse_world(read_yaml_file(path, WorldError), path)


@dataclass
class GridMap:
    """An occupancy grid: cells[row, col] with row 0 at origin y, values FREE/OCCUPIED/UNKNOWN."""

    cells: np.ndarray
    resolution: float
    origin: Tuple[float, float, float]

    @property
    def width(self):
        """Columns (x)."""
        return self.cells.shape[1]

    @property
    def height(self):
        """Rows (y)."""
        return self.cells.shape[0]

    def world_to_cell(self, x, y):
        """(row, col) of the cell holding the point (x, y) in the map frame."""
        return world_to_cells(x, y, self.origin, self.resolution)

    def cell_center(self, row, col):
        """The map-frame point at the centre of cell (row, col)."""
        return (self.origin[0] + (col + 0.5) * self.resolution,
                self.origin[1] + (row + 0.5) * self.resolution)

    def footprint_problem(self, x, y, yaw, length, width):
        """Why a length x width rectangle centred at (x, y), heading ``yaw``, cannot stand
        there (it leaves the grid or covers an occupied cell), or None when it can.

        The rectangle is sampled at half a cell, edges included, so no cell it touches is
        missed.
        """
        step = self.resolution / 2.0
        u = np.linspace(-length / 2, length / 2, int(math.ceil(length / step)) + 1)
        v = np.linspace(-width / 2, width / 2, int(math.ceil(width / step)) + 1)
        u, v = np.meshgrid(u, v)
        c, s = math.cos(yaw), math.sin(yaw)
        rows, cols = world_to_cells(x + c * u - s * v, y + s * u + c * v, self.origin,
                                    self.resolution)
        if not inside(rows, cols, self.cells.shape).all():
            return "the robot's footprint at (%.2f, %.2f) leaves the world" % (x, y)
        hits = self.cells[rows, cols] == OCCUPIED
        if hits.any():
            hx, hy = self.cell_center(int(rows[hits][0]), int(cols[hits][0]))
            return ("the robot's footprint at (%.2f, %.2f, yaw %.2f) overlaps an obstacle "
                    "near (%.2f, %.2f)" % (x, y, yaw, hx, hy))
        return None


def rasterize(world, include_unmapped):
    """The world's occupancy grid: every cell whose centre lies in a solid is occupied.

    include_unmapped: False for the static map, True for the ground truth.
    """
    x0, y0, x1, y1 = world.bounds
    res = world.resolution
    cols, rows = int(round((x1 - x0) / res)), int(round((y1 - y0) / res))
    cells = np.zeros((rows, cols), dtype=np.int8)
    xs = x0 + (np.arange(cols) + 0.5) * res
    ys = y0 + (np.arange(rows) + 0.5) * res
    for solid in world.solids:
        if not (solid.mapped or include_unmapped):
            continue
        cx, cy = solid.center
        hx, hy = solid.size[0] / 2, solid.size[1] / 2
        c, s = math.cos(solid.yaw), math.sin(solid.yaw)
        reach = math.hypot(hx, hy)
        col_lo, col_hi = np.searchsorted(xs, [cx - reach, cx + reach])
        row_lo, row_hi = np.searchsorted(ys, [cy - reach, cy + reach])
        if col_lo >= col_hi or row_lo >= row_hi:
            continue
        gx, gy = np.meshgrid(xs[col_lo:col_hi] - cx, ys[row_lo:row_hi] - cy)
        u, v = c * gx + s * gy, -s * gx + c * gy  # into the solid's own frame
        inside = (np.abs(u) <= hx) & (np.abs(v) <= hy)
        cells[row_lo:row_hi, col_lo:col_hi][inside] = OCCUPIED
    return GridMap(cells, res, (x0, y0, 0.0))


def write_map_server(grid, yaml_path, image_name=None):
    """Write ``grid`` as map_server YAML + PGM (trinary: 0 occupied, 254 free, 205 unknown)."""
    base = os.path.splitext(yaml_path)[0]
    image_name = image_name or os.path.basename(base) + ".pgm"
    image = np.full(grid.cells.shape, 205, dtype=np.uint8)
    image[grid.cells == FREE] = 254
    image[grid.cells == OCCUPIED] = 0
    image = np.flipud(image)  # PGM row 0 is the top of the map (largest y)
    pgm_path = os.path.join(os.path.dirname(yaml_path) or ".", image_name)
    with open(pgm_path, "wb") as stream:
        stream.write(b"P5\n%d %d\n255\n" % (grid.width, grid.height))
        stream.write(image.tobytes())
    meta = {"image": image_name, "resolution": grid.resolution,
            "origin": [float(v) for v in grid.origin], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196, "mode": "trinary"}
    with open(yaml_path, "w", encoding="utf-8") as stream:
        yaml.safe_dump(meta, stream, default_flow_style=None, sort_keys=False)
    return pgm_path


def _read_pgm(path):
    with open(path, "rb") as stream:
        data = stream.read()
    tokens = []
    pos = 0
    while len(tokens) < 4:  # magic, width, height, maxval; '#' comments allowed between
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while end < len(data) and not data[end:end + 1].isspace():
            end += 1
        if end == pos:
            raise WorldError("%s: truncated PGM header" % path)
        tokens.append(data[pos:end])
        pos = end
    magic, width, height, maxval = tokens[0], int(tokens[1]), int(tokens[2]), int(tokens[3])
    if magic == b"P5":
        if maxval > 255:
            raise WorldError("%s: 16-bit PGM is not supported" % path)
        pixels = np.frombuffer(data, dtype=np.uint8, count=width * height, offset=pos + 1)
    elif magic == b"P2":
        pixels = np.array(data[pos:].split()[:width * height], dtype=np.int64)
    else:
        raise WorldError("%s: not a PGM image (magic %r); convert it to PGM" % (path, magic))
    if pixels.size != width * height:
        raise WorldError("%s: image data shorter than %dx%d" % (path, width, height))
    return pixels.reshape(height, width).astype(np.float64) * (255.0 / maxval)


def read_map_server(yaml_path):
    """Read a map_server YAML + PGM as a :class:`GridMap` (trinary and scale modes)."""
    meta = read_yaml_file(yaml_path, WorldError)
    if not isinstance(meta, dict):
        raise WorldError("%s: expected a map_server YAML mapping" % yaml_path)
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise WorldError("%s: missing %s" % (yaml_path, key))
    image = os.path.join(os.path.dirname(yaml_path), str(meta["image"]))
    try:
        pixels = _read_pgm(image)
    except OSError as error:
        raise WorldError("%s: cannot read image %s: %s" % (yaml_path, image, error.strerror)) \
            from None
    occupied = float(meta.get("occupied_thresh", 0.65))
    free = float(meta.get("free_thresh", 0.196))
    p = pixels / 255.0 if meta.get("negate", 0) else (255.0 - pixels) / 255.0
    cells = np.full(p.shape, UNKNOWN, dtype=np.int8)
    cells[p > occupied] = OCCUPIED
    cells[p < free] = FREE
    if meta.get("mode", "trinary") == "scale":
        middle = (p >= free) & (p <= occupied)
        cells[middle] = np.round(99 * (p[middle] - free) / (occupied - free)).astype(np.int8)
    origin = _numbers(meta["origin"], 3, "%s: origin" % yaml_path)
    return GridMap(np.flipud(cells).copy(), _positive(meta["resolution"], "resolution"), origin)
