"""Map-frame points to grid cells: the one conversion every grid of the simulation uses
(row 0 at the origin's y, column 0 at its x, as nav_msgs/OccupancyGrid)."""
import numpy as np


def world_to_cells(x, y, origin, resolution):
    """(row, col) of the cell holding each map-frame point (x, y): ints for numbers, int
    arrays for arrays. Cells may lie outside the grid; see :func:`inside`."""
    rows = np.floor((np.asarray(y, dtype=float) - origin[1]) / resolution).astype(int)
    cols = np.floor((np.asarray(x, dtype=float) - origin[0]) / resolution).astype(int)
    if rows.ndim == 0:
        return int(rows), int(cols)
    return rows, cols


def inside(rows, cols, shape):
    """True (per element) where (rows, cols) is a cell of a grid of ``shape``."""
    return (rows >= 0) & (rows < shape[0]) & (cols >= 0) & (cols < shape[1])
