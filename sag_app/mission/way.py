"""A look at the way before the Approach walks it (our addition: ``mission.look_at_the_way``).

The eye-in-hand camera rides 0.6-0.9 m ahead of the base and, while it keeps a far object in
view, its depth reaches the floor only from about 2 m ahead: an obstacle beside the front legs
or a metre ahead of them is never mapped, and the walk takes the body into it (the room sweep:
a trunk and a thigh on boxes and cylinders the map never held). Before the walk the robot
stands, points the camera by the look-at law at the floor the body will cover first (the
:data:`WAY_BOX_M` ahead of the base, beside the footprint), one :data:`LOOK_POINTS_B` after the
other, until the map has seen that floor; then it finds the object again
(:class:`~sag_app.mission.recover.LookForObject`) and walks.

It looks only where the way is unknown and where it is likely to matter: the robot has turned
more than :data:`NEW_HEADING_RAD` away from every heading it has looked along (the start's
view and the front pan cover the first one), or the map already holds an obstacle within
:data:`CLUTTER_RADIUS_M`. An open floor walked straight on, such as a bottle thrown between two
people ahead, keeps the object in view throughout, and so does a moving object: the camera
stays on a bottle in flight.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from py_trees.common import Status

from sag_app.mission.leaf import MissionLeaf
from sag_app.robot.frames import wrap_angle

#: the floor checked before a walk, in the base frame [m]: x from .. to, |y| up to; the
#: footprint itself (the robot stands on it) is left out
WAY_BOX_M = (0.35, 1.9, 0.95)
#: the way counts as seen from this fraction of its floor [-]
WAY_SEEN = 0.6
#: the look's points, in the heading frame [m] (x ahead, y left, z above the floor), in the
#: order looked at
LOOK_POINTS_B = ((0.95, 0.6, 0.1), (0.95, -0.6, 0.1), (1.55, 0.45, 0.1), (1.55, -0.45, 0.1))
#: a point's floor (within this [m]) counts as seen from :data:`WAY_SEEN` of it ...
POINT_RADIUS_M = 0.35
#: ... or once it has been looked at this long [s]
POINT_MAX_S = 1.5
#: the camera holds a point at least this long [s] (two of the depth frames the map reads)
POINT_MIN_S = 0.45
#: a heading this far from every heading looked along faces floor not yet looked at [rad]
NEW_HEADING_RAD = math.radians(60.0)
#: an obstacle mapped this near the base [m] makes the way worth a look
CLUTTER_RADIUS_M = 2.0
#: an object estimate that moved more than this [m] in the last :data:`MOVING_WINDOW_S` [s] is
#: moving (a bottle in flight): the camera stays on it, and the walk starts without a look
MOVING_M, MOVING_WINDOW_S = 0.15, 0.5
#: the sample spacing of the way's floor [m]
_STEP_M = 0.05


def _grid(x0: float, x1: float, half_y: float) -> np.ndarray:
    xs = np.arange(x0, x1 + 1e-9, _STEP_M)
    ys = np.arange(-half_y, half_y + 1e-9, _STEP_M)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


@functools.cache
def way_samples_b(front: float, rear: float, half_width: float) -> np.ndarray:
    """Sample points of the way's floor in the base frame [m] (N, 2): :data:`WAY_BOX_M`
    without the footprint (``front`` ahead of the base origin, ``rear`` behind it,
    ``half_width`` either side [m]; built once per footprint; read-only)."""
    pts = _grid(*WAY_BOX_M)
    under = (pts[:, 0] <= front) & (pts[:, 0] >= -rear) & (np.abs(pts[:, 1]) <= half_width)
    out = pts[~under]
    out.flags.writeable = False
    return out


def _disc(radius: float) -> np.ndarray:
    pts = _grid(-radius, radius, radius)
    return pts[np.hypot(pts[:, 0], pts[:, 1]) <= radius]


class _WayLeaf(MissionLeaf):
    """Shared: the way's floor in the world, and how much of it the map has seen."""

    def _to_world(self, pts_b: np.ndarray) -> np.ndarray:
        p_base, yaw = self.ctx.base_pose()
        c, s = math.cos(yaw), math.sin(yaw)
        x, y = pts_b[:, 0], pts_b[:, 1]
        return np.stack([p_base[0] + c * x - s * y, p_base[1] + s * x + c * y], axis=1)

    def way_seen(self) -> float:
        """The fraction of the way's floor the map has seen."""
        obstacles = self.ctx.obstacles
        assert obstacles is not None
        p = obstacles.params
        samples = way_samples_b(p.body_front_m, p.body_rear_m, p.body_half_width_m)
        return obstacles.seen_fraction(self._to_world(samples))


class WaySeen(_WayLeaf):
    """Condition: no look at the way is needed (module doc): the switch is off, there is no
    map, the way's floor is seen, or the robot faces a heading it has looked along and no
    obstacle is mapped near it; or none is possible: the object is moving (its estimate moved
    more than :data:`MOVING_M` in the last :data:`MOVING_WINDOW_S`, a bottle in flight). A
    look is needed: FAILURE."""

    def update(self) -> Status:
        ctx = self.ctx
        if not ctx.params.look_at_the_way or ctx.obstacles is None:
            return Status.SUCCESS
        p_base, yaw = ctx.base_pose()
        new_heading = all(abs(wrap_angle(yaw - y)) > NEW_HEADING_RAD for y in ctx.way_yaws)
        clutter = ctx.obstacles.occupied_within(p_base[:2], CLUTTER_RADIUS_M, ctx.tracker.p_w)
        if not (new_heading or clutter) or ctx.tracker.moved(ctx.now, MOVING_WINDOW_S, MOVING_M):
            return Status.SUCCESS  # (a moving object: the camera stays on it)
        return Status.SUCCESS if self.way_seen() >= WAY_SEEN else Status.FAILURE


class LookAtTheWay(_WayLeaf):
    """Stand, hold the wrist point, and point the camera (look-at law) at each of
    :data:`LOOK_POINTS_B` whose floor is not yet seen, for :data:`POINT_MIN_S` to
    :data:`POINT_MAX_S` each. SUCCESS once the way's floor is seen or every point was looked
    at; the heading is then one looked along. Bound it with a ``Timeout``."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._wr = np.zeros(3)
        self._k = 0
        self._t_point = 0.0
        self._disc = _disc(POINT_RADIUS_M)

    def initialise(self) -> None:
        """Hold the wrist point where it is; start with the first point."""
        super().initialise()
        self._wr = self.ctx.p_wr_h.copy()
        self._k = 0
        self._t_point = self.ctx.now

    def _point_seen(self, k: int) -> bool:
        obstacles = self.ctx.obstacles
        assert obstacles is not None
        centre = np.asarray(LOOK_POINTS_B[k][:2])
        return obstacles.seen_fraction(self._to_world(self._disc + centre)) >= WAY_SEEN

    def update(self) -> Status:
        """Look at the current point; move on once its floor is seen or its time is up."""
        ctx = self.ctx
        if ctx.obstacles is None:
            return Status.SUCCESS
        held = ctx.now - self._t_point
        if held >= POINT_MAX_S or (held >= POINT_MIN_S and self._point_seen(self._k)):
            self._k += 1
            self._t_point = ctx.now
            while self._k < len(LOOK_POINTS_B) and self._point_seen(self._k):
                self._k += 1
        if self._k >= len(LOOK_POINTS_B) or (self._k > 0 and self.way_seen() >= WAY_SEEN):
            ctx.way_yaws.append(ctx.base_pose()[1])
            self.stand()
            return Status.SUCCESS
        point_h = np.asarray(LOOK_POINTS_B[self._k], dtype=float)
        point_h[2] -= ctx.base_pose()[0][2]  # H's origin is the base's: the floor lies below
        self.write_look(self._wr, point_h)
        self.stand()
        return Status.RUNNING
