"""The Approach's planner: paths keep their clearance from a map's obstacles, a blocked map
gives none, and the route walks straight when nothing is in the way."""

from __future__ import annotations

import math

import numpy as np
import pytest
from obstacle_maps import map_with_boxes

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


def test_a_straight_walk_the_guard_stands_is_planned_around() -> None:
    # the straight walk's own test passes (the box is off the line), but the walk's guard
    # stood it: the route is planned, a path to a stance the robot may stand at
    target = np.array([3.2, 0.0, 0.6])
    route = Route(_map_with_box((1.8, 1.0), 0.2), 0.35)
    route.update(0.0, np.zeros(2), target, 0.7)
    assert route.waypoints is None and not route.blocked
    route.update(2.0, np.zeros(2), target, 0.7, straight_stood=True)
    assert route.waypoints and not route.blocked
    stance = route.waypoints[-1]
    yaw = math.atan2(*(target[:2] - stance)[::-1])
    assert route.obstacles.may_stand(stance, yaw, target)


def _table_map() -> ObstacleMap:
    """A table's top 4.2-4.7 m by -0.5-0.5 m and a chair between it and the start."""
    return map_with_boxes((4.2, 4.7, -0.5, 0.5), (1.45, 1.85, -0.1, 0.3))


def test_the_planner_goal_is_where_the_stance_test_lets_the_robot_stand() -> None:
    m = _table_map()
    grid = m.window()
    start = np.array([0.0, -1.5])
    near_table = np.array([3.3, 0.0])  # 0.9 m from the table: within the 1.01 m clearance
    facing_x = lambda pts: m.may_stand_many(pts, np.zeros(len(pts)))  # noqa: E731
    path = plan_path(grid, start, near_table, 1.01, may_stand=facing_x)
    assert path is not None and np.allclose(path[-1], near_table)
    # every cell the path crosses within the clearance is one the robot may stand on
    for a, b in zip(path[:-1], path[1:], strict=True):
        for s in np.linspace(0.0, 1.0, 40):
            p = a + s * (b - a)
            assert m.may_stand(p, 0.0) or float(np.hypot(*(p - near_table))) < CELL
    on_edge = np.array([3.5, 0.0])  # its nose over the table
    assert plan_path(grid, start, on_edge, 1.01, may_stand=facing_x) is None


@pytest.mark.parametrize("start", [(0.0, 0.0), (0.34, -0.41), (0.7, -0.73), (0.0, 1.0)])
def test_the_route_finds_a_stance_before_a_table_behind_a_chair(start: tuple[float, float]) -> None:
    m = _table_map()
    target = np.array([4.27, 0.1, 0.83])
    route = Route(m, 0.35)
    route.update(0.0, np.array(start), target, 0.7)
    assert not route.blocked
    stance = route.waypoints[-1] if route.waypoints else None
    if stance is not None:
        yaw = math.atan2(*(target[:2] - stance)[::-1])
        assert m.may_stand(stance, yaw, target)
        assert abs(float(np.hypot(*(target[:2] - stance))) - 1.05) < 1e-9


def test_beside_a_wide_table_the_stance_is_farther_out_and_the_walk_ends_there() -> None:
    # the object 0.45 m inside a 0.9 x 1.8 m table's edges: at the Approach's distance the
    # footprint's front meets the table at every turn; farther out it clears it
    m = map_with_boxes((2.85, 3.75, -0.9, 0.9))
    target = np.array([3.3, 0.0, 0.8])
    route = Route(m, 0.35)
    route.update(0.0, np.zeros(2), target, 0.7, straight_stood=True)
    assert not route.blocked and route.waypoints and route.extra > 0.0
    stance = route.waypoints[-1]
    assert abs(float(np.hypot(*(target[:2] - stance))) - (1.05 + route.extra)) < 1e-9
    yaw = math.atan2(*(target[:2] - stance)[::-1])
    assert m.may_stand(stance, yaw, target)
    # no stance at the Approach's own distance would do
    for turn in range(-120, 121, 10):
        side = math.radians(turn)
        nominal = target[:2] - 1.05 * np.array([math.cos(side), math.sin(side)])
        assert not m.may_stand(nominal, side, target)
    # a new walk forgets the farther stance
    route.reset()
    assert route.extra == 0.0


def test_a_side_where_the_object_was_out_of_reach_is_not_stood_on_again() -> None:
    # nothing in the way: the straight stance; once that side (object -> base heading pi) is
    # noted out of reach, the route plans a stance more than 25 deg round the object from it,
    # the footprint clear there; an object estimated elsewhere is not affected
    target = np.array([3.2, 0.0, 0.6])
    unreachable: list[tuple[np.ndarray, float]] = []
    route = Route(ObstacleMap(ObstacleParams()), 0.35, unreachable)
    route.update(0.0, np.zeros(2), target, 0.7)
    assert route.waypoints is None
    unreachable.append((target[:2] + np.array([0.1, 0.1]), math.pi))
    route.update(2.0, np.zeros(2), target, 0.7)
    assert route.waypoints and not route.blocked
    stance = route.waypoints[-1]
    side = math.atan2(*(stance - target[:2])[::-1])
    assert abs(math.remainder(side - math.pi, math.tau)) >= math.radians(25.0) - 1e-9
    assert abs(float(np.hypot(*(target[:2] - stance))) - 1.05) < 1e-9
    elsewhere = np.array([3.2, 1.0, 0.6])  # 1 m from the noted object
    route.update(4.0, np.zeros(2), elsewhere, 0.7)
    assert route.waypoints is None
