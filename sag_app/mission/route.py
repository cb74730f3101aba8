"""The Approach's way to its stance: straight at the object, or around what the map holds.

The stance is where the base stands when the Approach ends: ``distance`` [m] from the shoulder
to the object, facing it. It is first sought on the line from the base to the object (the
paper's straight Approach). When the footprint, walked straight there, would cover a mapped
obstacle (:meth:`~sag_app.mission.obstacle_map.ObstacleMap.segment_clear`), the stance is
sought around the object (:data:`STANCE_TURNS`, the smallest turn first) where the robot,
facing the object, may stand (:meth:`~sag_app.mission.obstacle_map.ObstacleMap.may_stand`),
and a path to it planned (:func:`~sag_app.mission.path_planner.plan_path`). The path keeps the
footprint's turning circle (its farthest corner from the base origin, with the margin) from
every obstacle (the base faces the object while it walks the route, so the body may lie any
way round on it) except in the stance's neighbourhood, within the footprint's half-length
with the margin: there, where the body lies
as it will stand, the same :meth:`may_stand`, facing the object, decides. The route is renewed
every :data:`REPLAN_S` as the map grows.

A side of the object where the robot has stood with the object beyond the arm's reach (the
map stood the Grasp's walk in short of it: a table's edge; ``unreachable``) is not stood on
again: stances within :data:`UNREACHABLE_SIDE_RAD` of it are skipped, the straight one too,
for an object estimated within :data:`UNREACHABLE_SAME_M` of where it was then.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.path_planner import plan_path

__all__ = ["Route"]

FloatArray = NDArray[np.float64]

#: the stance's turns about the object tried in order [deg] (0: on the line from the base):
#: every 10° up to 120° either way, the smallest first (beside a table the line from the base
#: may miss the clear floor by a few degrees)
STANCE_TURNS = (0.0, *(sign * 10.0 * k for k in range(1, 13) for sign in (1.0, -1.0)))
#: how much farther from the object than the Approach's distance a stance may be [m], tried in
#: order, each at every turn of STANCE_TURNS: beside a table wider than the footprint the
#: footprint's front corners meet its long sides at every turn (five of the room sweep's 40
#: runs stood for good at their start); the Grasp walks in (or back) to its own, longer,
#: distance from there
STANCE_EXTRA_M = (0.0, 0.1, 0.2, 0.3)
REPLAN_S = 1.0  # the route is renewed this often [s]
#: a stance this near (in its side's heading from the object) to one where the object was out
#: of reach is not sought [rad] ...
UNREACHABLE_SIDE_RAD = math.radians(25.0)
#: ... for an object estimated this near to where it was then [m]
UNREACHABLE_SAME_M = 0.3
REACHED_M = 0.15  # a waypoint is passed within this distance [m]


class Route:
    """The current route of one Approach: None (straight) or the waypoints still ahead.

    Args:
        obstacles: the robot's obstacle map.
        shoulder_x: the shoulder's forward offset from the base [m].
        unreachable: the stances where the object was out of reach (the object's world xy
            [m], the side's heading object -> base [rad]): ``MissionContext.
            unreachable_stances``, read at every planning.
    """

    def __init__(
        self,
        obstacles: ObstacleMap,
        shoulder_x: float,
        unreachable: list[tuple[FloatArray, float]] | None = None,
    ) -> None:
        self.obstacles = obstacles
        self.shoulder_x = shoulder_x
        self.unreachable = [] if unreachable is None else unreachable
        self.waypoints: list[FloatArray] | None = None
        self.blocked = False  # no stance and path found at the last planning
        self.extra = 0.0  # how much farther than the Approach's distance the stance is [m]
        self.walks = 0  # walks (resets) so far
        self._t_plan = -math.inf

    def reset(self) -> None:
        """Forget the route (a new Approach)."""
        self.waypoints, self.blocked, self._t_plan, self.extra = None, False, -math.inf, 0.0
        self.walks += 1

    def update(
        self,
        now: float,
        base_xy: FloatArray,
        target_w: FloatArray,
        distance: float,
        straight_stood: bool = False,
    ) -> None:
        """Renew the route if it is due; ``straight_stood``: the walk's guard stands the
        straight walk, so a route is planned even where the straight walk's test passes."""
        if now - self._t_plan < REPLAN_S:
            self._drop_reached(base_xy)
            return
        self._t_plan = now
        target = np.asarray(target_w[:2], dtype=np.float64)
        rel = target - base_xy
        bearing = math.atan2(rel[1], rel[0])
        reach = distance + self.shoulder_x
        straight = target - reach * np.array([math.cos(bearing), math.sin(bearing)])
        avoid = self._avoided(target)
        if not straight_stood and not _near_side(bearing, avoid) and \
                self.obstacles.segment_clear(base_xy, straight, bearing, target_w):  # fmt: skip
            self.waypoints, self.blocked, self.extra = None, False, 0.0
            return
        # the base faces the object, not the route: the footprint with its margin, any way
        # round, within its turning circle (and a cell, the map's resolution)
        p = self.obstacles.params
        clearance = self.obstacles.turn_radius + p.cell_m
        grid = self.obstacles.window(target_w)
        goal_radius = 0.5 * (p.body_front_m + p.body_rear_m) + p.margin_m
        for extra in STANCE_EXTRA_M:
            for turn in STANCE_TURNS:
                side = bearing + math.radians(turn)
                stance = target - (reach + extra) * np.array([math.cos(side), math.sin(side)])
                if _near_side(side, avoid) or not self.obstacles.may_stand(stance, side, target_w):
                    continue
                path = plan_path(
                    grid, base_xy, stance, clearance,
                    may_stand=self._facing(target_w), goal_radius=goal_radius,
                )  # fmt: skip
                if path is not None:
                    self.waypoints, self.blocked, self.extra = path[1:], False, extra
                    return
        self.waypoints, self.blocked, self.extra = None, True, 0.0

    def on_avoided_side(self, base_xy: FloatArray, target_w: FloatArray) -> bool:
        """Whether the base stands on a side of the object where it was out of reach."""
        rel = np.asarray(target_w[:2], dtype=np.float64) - base_xy
        return _near_side(math.atan2(rel[1], rel[0]), self._avoided(target_w))

    def _avoided(self, target_w: FloatArray) -> list[float]:
        """The sides [rad] (object -> base) where this object was out of reach."""
        target = np.asarray(target_w[:2], dtype=np.float64)
        return [side for xy, side in self.unreachable
                if float(np.hypot(*(xy - target))) < UNREACHABLE_SAME_M]  # fmt: skip

    def _facing(self, target_w: FloatArray) -> Callable[[FloatArray], NDArray[np.bool_]]:
        """The map's stance test at world points [m] (K, 2), each facing the object."""

        def may_stand(points: FloatArray) -> NDArray[np.bool_]:
            rel = target_w[:2] - points
            yaw = np.arctan2(rel[:, 1], rel[:, 0])
            return self.obstacles.may_stand_many(points, yaw, target_w)

        return may_stand

    def _drop_reached(self, base_xy: FloatArray) -> None:
        while self.waypoints and len(self.waypoints) > 1:
            if float(np.hypot(*(self.waypoints[0] - base_xy))) > REACHED_M:
                break
            self.waypoints.pop(0)

    def velocity(self, base_xy: FloatArray, yaw: float, speed: float) -> tuple[float, float]:
        """The heading-frame velocity [m/s] towards the next waypoint at ``speed``."""
        assert self.waypoints
        d = self.waypoints[0] - base_xy
        direction = math.atan2(d[1], d[0]) - yaw
        return speed * math.cos(direction), speed * math.sin(direction)


def _near_side(bearing: float, avoid: list[float]) -> bool:
    """Whether a stance facing the object along ``bearing`` [rad] (base -> object) lies within
    :data:`UNREACHABLE_SIDE_RAD` of a side in ``avoid`` (headings object -> base [rad])."""
    side = bearing + math.pi  # the heading object -> base
    return any(abs(math.remainder(side - a, math.tau)) < UNREACHABLE_SIDE_RAD for a in avoid)
