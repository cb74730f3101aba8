"""The Approach's planner: paths keep their clearance from a map's obstacles, a blocked map
gives none, and the route walks straight when nothing is in the way."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.params import ObstacleParams
from sag_app.mission.path_planner import GridWindow, plan_path
from sag_app.mission.route import Route

CELL = 0.05


def _grid(n: int = 120) -> GridWindow:
    """An empty 6 m x 6 m grid with its corner at (-1, -3)."""
    return GridWindow(np.zeros((n, n), dtype=bool), CELL, (-1.0, -3.0))


def _block(grid: GridWindow, x0: float, x1: float, y0: float, y1: float) -> None:
    r0, c0 = grid.index(np.array([x0, y0]))
    r1, c1 = grid.index(np.array([x1, y1]))
    grid.occupied[r0 : r1 + 1, c0 : c1 + 1] = True


def _clearance_along(grid: GridWindow, path: list[np.ndarray]) -> float:
    """The least distance [m] from the path (sampled every 1 cm) to an occupied cell centre."""
    rows, cols = np.nonzero(grid.occupied)
    centres = np.stack([grid.centre(r, c) for r, c in zip(rows, cols, strict=True)])
    least = math.inf
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.hypot(*(b - a)) / 0.01))
        for s in np.linspace(0.0, 1.0, n):
            p = a + s * (b - a)
            least = min(least, float(np.min(np.hypot(*(centres - p).T))))
    return least


def test_an_empty_map_gives_the_straight_line() -> None:
    path = plan_path(_grid(), np.array([0.0, 0.0]), np.array([4.0, 0.5]), 0.9)
    assert path is not None and len(path) == 2


@pytest.mark.parametrize("clearance", [0.5, 0.9])
def test_a_path_around_a_box_keeps_its_clearance(clearance: float) -> None:
    grid = _grid()
    _block(grid, 1.6, 2.2, -0.3, 0.3)
    start, goal = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    path = plan_path(grid, start, goal, clearance)
    assert path is not None and len(path) > 2
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    assert _clearance_along(grid, path) >= clearance - CELL  # the cells' own resolution


def test_a_wall_across_the_room_gives_no_path() -> None:
    grid = _grid()
    _block(grid, 1.8, 2.0, -3.0, 3.0)
    assert plan_path(grid, np.array([0.0, 0.0]), np.array([4.0, 0.0]), 0.5) is None


def test_a_gap_narrower_than_the_clearance_is_not_taken() -> None:
    grid = _grid()
    _block(grid, 1.8, 2.0, -3.0, -0.4)
    _block(grid, 1.8, 2.0, 0.4, 3.0)  # a 0.8 m gap: open to 0.35, closed to 0.5
    start, goal = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    assert plan_path(grid, start, goal, 0.35) is not None
    assert plan_path(grid, start, goal, 0.5) is None


def _map_with_box(centre: tuple[float, float], half: float) -> ObstacleMap:
    m = ObstacleMap(ObstacleParams())
    p = m.params
    for x in np.arange(centre[0] - half, centre[0] + half, p.cell_m / 2):
        for y in np.arange(centre[1] - half, centre[1] + half, p.cell_m / 2):
            ix = int((x + p.extent_m) / p.cell_m)
            iy = int((y + p.extent_m) / p.cell_m)
            m.evidence[iy, ix] = p.max_evidence
    return m


def test_the_route_is_straight_without_obstacles_and_plans_around_one() -> None:
    target = np.array([3.2, 0.0, 0.6])
    free = Route(ObstacleMap(ObstacleParams()), 0.35)
    free.update(0.0, np.zeros(2), target, 0.7)
    assert free.waypoints is None and not free.blocked
    blocked = Route(_map_with_box((1.8, 0.0), 0.2), 0.35)
    blocked.update(0.0, np.zeros(2), target, 0.7)
    assert blocked.waypoints and not blocked.blocked
    stance = blocked.waypoints[-1]
    assert abs(float(np.hypot(*(target[:2] - stance))) - 1.05) < 1e-9  # distance + shoulder
    # the footprint at the stance, facing the object, is clear of the box
    yaw = math.atan2(*(target[:2] - stance)[::-1])
    assert blocked.obstacles.footprint_hits(stance, yaw, target) == 0
