"""A path for the base around what the obstacle map holds: scikit-image's minimum-cost path
(:class:`skimage.graph.MCP_Geometric`, Dijkstra on the grid's 8-neighbourhood) over a cost
grid made from the map.

The grid is the map's, cut to a window around the start and the goal. A cell nearer than
``clearance`` [m] to an occupied cell (SciPy's Euclidean distance transform) cannot be
entered: the base keeps its body's half-width and a margin from every obstacle. Beyond that a
cell costs more the nearer it is to an obstacle (up to ``soft`` [m] farther), so the path
keeps off walls where the room allows. The cells near the start are always open (the robot
stands where it stands). Near the goal the clearance is the caller's own test of a place to
stand (``may_stand``, for the route the obstacle map's footprint facing the object: a stance
beside a table is nearer to it than the footprint's turning circle): the closed cells within
``goal_radius`` of the goal are opened where it holds, and a goal where it does not hold has no
path. Without that test the cells within ``open_radius`` of the goal are opened. The cheapest
path is then shortened: a waypoint is dropped where the straight line between its neighbours
stays off the closed cells.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["GridWindow", "plan_path"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: the extra cost of a cell at an obstacle's clearance, falling to 0 at ``soft`` beyond it
SOFT_WEIGHT = 4.0


@dataclass(frozen=True)
class GridWindow:
    """A map's occupancy (row = y, column = x) with its geometry: cell [m] and the world
    coordinates of cell (0, 0)'s corner [m]."""

    occupied: BoolArray
    cell: float
    origin: tuple[float, float]

    def index(self, xy: FloatArray) -> tuple[int, int]:
        """(row, column) of a world point, clipped into the grid."""
        col = int((xy[0] - self.origin[0]) / self.cell)
        row = int((xy[1] - self.origin[1]) / self.cell)
        n_rows, n_cols = self.occupied.shape
        return min(max(row, 0), n_rows - 1), min(max(col, 0), n_cols - 1)

    def centre(self, row: int, col: int) -> FloatArray:
        """The world point [m] (2,) at a cell's centre."""
        return np.array(
            [self.origin[0] + (col + 0.5) * self.cell, self.origin[1] + (row + 0.5) * self.cell]
        )


def plan_path(
    grid: GridWindow,
    start: FloatArray,
    goal: FloatArray,
    clearance: float,
    soft: float = 0.5,
    open_radius: float = 0.3,
    may_stand: Callable[[FloatArray], BoolArray] | None = None,
    goal_radius: float = 0.8,
) -> list[FloatArray] | None:
    """World waypoints [m] (2,) from ``start`` to ``goal`` (both included), or None when no
    path keeps ``clearance`` [m] from the occupied cells (module doc). ``may_stand`` maps
    world points [m] (K, 2) to (K,) booleans: whether the robot may stand there."""
    from scipy.ndimage import distance_transform_edt  # imported at the first plan (~0.2 s)
    from skimage.graph import MCP_Geometric

    window = _window(grid, start, goal, margin=2.0 + clearance + soft)
    occ = window.occupied
    if occ.any():
        distance = distance_transform_edt(~occ) * window.cell  # [m] to the nearest occupied
    else:
        distance = np.full(occ.shape, np.inf)
    closed = distance < clearance
    cost = 1.0 + SOFT_WEIGHT * np.clip((clearance + soft - distance) / soft, 0.0, 1.0)
    s, g = window.index(start), window.index(goal)
    if may_stand is None:
        _open_disc(closed, g, open_radius / window.cell)
    else:
        _open_stands(closed, window, g, goal_radius, may_stand)
        if closed[g]:
            return None
    _open_disc(closed, s, open_radius / window.cell)
    cost = np.where(closed, np.inf, cost)
    mcp = MCP_Geometric(cost, fully_connected=True)
    cumulative, _ = mcp.find_costs([s], [g])
    if not np.isfinite(cumulative[g]):
        return None
    cells = mcp.traceback(g)
    points = [window.centre(r, c) for r, c in _shortcut(cells, closed)]
    points[0], points[-1] = np.asarray(start, float).copy(), np.asarray(goal, float).copy()
    return points


def _window(grid: GridWindow, a: FloatArray, b: FloatArray, margin: float) -> GridWindow:
    """The part of ``grid`` within ``margin`` [m] of the box around ``a`` and ``b``."""
    lo = np.minimum(a, b) - margin
    hi = np.maximum(a, b) + margin
    r0, c0 = grid.index(lo)
    r1, c1 = grid.index(hi)
    origin = (grid.origin[0] + c0 * grid.cell, grid.origin[1] + r0 * grid.cell)
    return GridWindow(grid.occupied[r0 : r1 + 1, c0 : c1 + 1], grid.cell, origin)


def _open_disc(closed: BoolArray, centre: tuple[int, int], radius_cells: float) -> None:
    r = int(math.ceil(radius_cells))
    rows, cols = closed.shape
    r0, r1 = max(centre[0] - r, 0), min(centre[0] + r + 1, rows)
    c0, c1 = max(centre[1] - r, 0), min(centre[1] + r + 1, cols)
    yy, xx = np.mgrid[r0:r1, c0:c1]
    inside = (yy - centre[0]) ** 2 + (xx - centre[1]) ** 2 <= radius_cells**2
    closed[r0:r1, c0:c1] &= ~inside


def _open_stands(
    closed: BoolArray,
    window: GridWindow,
    centre: tuple[int, int],
    radius: float,
    may_stand: Callable[[FloatArray], BoolArray],
) -> None:
    """Open the closed cells within ``radius`` [m] of ``centre`` where ``may_stand`` holds."""
    r = int(math.ceil(radius / window.cell))
    rows, cols = closed.shape
    yy, xx = np.mgrid[max(centre[0] - r, 0) : min(centre[0] + r + 1, rows),
                      max(centre[1] - r, 0) : min(centre[1] + r + 1, cols)]  # fmt: skip
    near = ((yy - centre[0]) ** 2 + (xx - centre[1]) ** 2) * window.cell**2 <= radius**2
    near &= closed[yy, xx]
    ry, rx = yy[near], xx[near]
    if ry.size == 0:
        return
    points = np.stack([window.origin[0] + (rx + 0.5) * window.cell,
                       window.origin[1] + (ry + 0.5) * window.cell], axis=1)  # fmt: skip
    ok = may_stand(points)
    closed[ry[ok], rx[ok]] = False


def _line_open(closed: BoolArray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """Whether the straight line between two cells crosses no closed cell."""
    n = max(abs(b[0] - a[0]), abs(b[1] - a[1]), 1) * 2
    rows = np.rint(np.linspace(a[0], b[0], n + 1)).astype(int)
    cols = np.rint(np.linspace(a[1], b[1], n + 1)).astype(int)
    return not bool(closed[rows, cols].any())


def _shortcut(cells: list[tuple[int, int]], closed: BoolArray) -> list[tuple[int, int]]:
    """Drop the waypoints whose neighbours see each other over open cells (greedy, from the
    start: the farthest cell in sight is the next waypoint)."""
    out = [cells[0]]
    i = 0
    while i < len(cells) - 1:
        j = len(cells) - 1
        while j > i + 1 and not _line_open(closed, cells[i], cells[j]):
            j -= 1
        out.append(cells[j])
        i = j
    return out
