"""The obstacles the robot has seen, on a grid of the floor, and a guard for its walks.

The map is built only from what the robot senses: the eye-in-hand camera's depth, thinned to
points in the base frame by the vision worker (:class:`~sag_app.sim.camera.DepthPoints`), put
in the world through the robot's own estimate of its base pose. No ground truth of the
obstacles is read.

Each depth frame gives a cell of the grid (``cell_m``, world-fixed, ``|x|, |y| < extent_m``)
evidence:

* **+2** when a point above the floor (``min_height_m < z < max_height_m``) falls in it: an
  obstacle's surface;
* **-1** when only floor points (``z < floor_height_m``) fall in it: the ray reached the floor
  there, so nothing stands on it now (people and the robot's own shadow move on).

Evidence saturates at ``0 .. max_evidence``; a cell is *occupied* from ``occupied_evidence``.
A cell is *seen* once a frame has put a floor or obstacle point in it (:attr:`ObstacleMap.seen`):
what the robot knows nothing about is told apart from what it knows to be free
(:meth:`ObstacleMap.seen_fraction`).
Points inside the robot's own footprint (its legs seen from the hand) are not evidence of an
obstacle. Everything else is mapped, the target's support too: the cells within
``target_clear_m`` of the target's *current* estimate (the object and what it stands on, which
the robot must come close to) are left out when the guard reads the map, so a stool the
object is taken from is an obstacle from then on.

:meth:`ObstacleMap.clear_walk` is the walk's guard: the footprint (``body_front_m`` ahead of
the base origin, ``body_rear_m`` behind it, ``body_half_width_m`` either side, plus
``margin_m``), moved along the commanded velocity for ``horizon_s``, must not cover more
occupied cells than it covers now; the velocity is halved until it does, down to a stand. A
robot already touching something may so always walk out of it, never further in. The last
steps into a grasp the guard stood out of reach use a footprint whose front is the body's own
(``dock_front_m``, the ``dock`` arguments; :class:`~sag_app.mission.grasp.WalkIntoWorkspace`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sag_app.mission.params import ObstacleParams
from sag_app.mission.path_planner import GridWindow
from sag_app.robot.frames import rot_of_quat_xyzw
from sag_app.robot.state import RobotState

__all__ = ["ObstacleMap"]

FloatArray = NDArray[np.float64]

#: the guard's velocity scalings, tried in order; when none is clear, a stand
_SCALES = (1.0, 0.5, 0.25)
#: a turn in place is checked at headings this far apart [rad]
TURN_STEP = math.radians(10.0)


class ObstacleMap:
    """An evidence grid of the floor (module doc).

    Attributes:
        evidence: (n, n) int16 evidence per cell, row = y, column = x.
        seen: (n, n) cells a floor or obstacle point has fallen in.
        frames: depth frames inserted so far; slowed_walks: guard calls that slowed a walk.
    """

    def __init__(self, params: ObstacleParams) -> None:
        self.params = params
        self.n = int(math.ceil(2.0 * params.extent_m / params.cell_m))
        self.evidence = np.zeros((self.n, self.n), dtype=np.int16)
        self._flat = self.evidence.reshape(-1)
        self.seen = np.zeros((self.n, self.n), dtype=bool)
        self._seen_flat = self.seen.reshape(-1)
        self.frames = 0
        self.slowed_walks = 0
        front, rear, width = params.body_front_m, params.body_rear_m, params.body_half_width_m
        margin = params.margin_m
        #: sample points covering the footprint with its margin, base frame [m] (2, N)
        self._footprint = _samples(front, rear, width, margin, params.cell_m)
        dock = params.dock_front_m
        #: the same with the front at ``dock_front_m`` (the last steps into a grasp; the
        #: footprint's own where that is none)
        self._dock_footprint = (
            self._footprint if dock is None else _samples(dock, rear, width, margin, params.cell_m)
        )
        #: the footprint's half-sizes [m] (2,) about its centre, ``_centre_x`` [m] ahead of the
        #: base origin (0 for the default, centred footprint)
        self._body_half = np.array([0.5 * (front + rear), width])
        self._centre_x = 0.5 * (front - rear)
        #: the footprint's farthest corner from the base origin, with the margin [m]: the
        #: circle it sweeps turning in place
        self.turn_radius = float(np.hypot(max(front, rear) + margin, width + margin))
        #: either footprint's samples lie within this many cells of the base's cell, any yaw
        longest = max(front, rear, dock or 0.0) + margin
        self._reach_cells = int(math.ceil(np.hypot(longest, width + margin) / params.cell_m)) + 1

    # --- building ---------------------------------------------------------------------------

    def insert(self, points_b: NDArray[np.float32], state: RobotState) -> None:
        """Add one depth frame's points (base frame [m] (N, 3)) seen from ``state`` (the robot's
        estimate at the frame's time)."""
        p = self.params
        pts = np.asarray(points_b, dtype=np.float64)
        inside = (np.abs(pts[:, 0] - self._centre_x) < self._body_half[0]) & (
            np.abs(pts[:, 1]) < self._body_half[1]
        )
        pts = pts[~inside]
        R_wb = rot_of_quat_xyzw(state.base_quat_xyzw)
        p_w = pts @ R_wb.T + state.base_pos
        z = p_w[:, 2]
        cells = self._cells(p_w[:, 0], p_w[:, 1])
        valid = cells >= 0
        hit = valid & (z > p.min_height_m) & (z < p.max_height_m)
        floor = valid & (z < p.floor_height_m)
        occupied = np.unique(cells[hit])
        free = np.setdiff1d(np.unique(cells[floor]), occupied, assume_unique=True)
        ev = self._flat
        ev[occupied] = np.minimum(ev[occupied] + 2, p.max_evidence)
        ev[free] = np.maximum(ev[free] - 1, 0)
        self._seen_flat[occupied] = True
        self._seen_flat[free] = True
        self.frames += 1

    def _cells(self, x: FloatArray, y: FloatArray) -> NDArray[np.intp]:
        """Flat cell indices of world points [m]; -1 outside the grid."""
        p = self.params
        ix = np.floor((x + p.extent_m) / p.cell_m).astype(np.intp)
        iy = np.floor((y + p.extent_m) / p.cell_m).astype(np.intp)
        ok = (ix >= 0) & (ix < self.n) & (iy >= 0) & (iy < self.n)
        return np.where(ok, iy * self.n + ix, -1)

    # --- reading ----------------------------------------------------------------------------

    def seen_fraction(self, points_w: FloatArray) -> float:
        """The fraction of world points [m] (N, 2) whose cells are :attr:`seen` (points
        outside the grid count as not seen; 1.0 for no points)."""
        pts = np.asarray(points_w, dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0:
            return 1.0
        cells = self._cells(pts[:, 0], pts[:, 1])
        seen = (cells >= 0) & self._seen_flat[np.maximum(cells, 0)]
        return float(np.count_nonzero(seen)) / len(pts)

    def occupied_within(
        self, xy: FloatArray, radius: float, target_w: FloatArray | None = None
    ) -> bool:
        """Whether an occupied cell lies within ``radius`` [m] of world ``xy`` [m] (2,), the
        cells within ``target_clear_m`` of ``target_w`` left out."""
        xy = np.asarray(xy, dtype=np.float64)
        centres = self._occupied_centres(xy - radius, xy + radius, target_w)
        if len(centres) == 0:
            return False
        return bool((np.hypot(*(centres - xy).T) < radius).any())

    @property
    def occupied(self) -> NDArray[np.bool_]:
        """(n, n) cells held to be occupied."""
        return self.evidence >= self.params.occupied_evidence

    def occupied_points(self) -> FloatArray:
        """Centres of the occupied cells in the world [m] (M, 2), for plots and the recording."""
        iy, ix = np.nonzero(self.occupied)
        c, e = self.params.cell_m, self.params.extent_m
        return np.stack([(ix + 0.5) * c - e, (iy + 0.5) * c - e], axis=1)

    def window(self, target_w: FloatArray | None = None) -> GridWindow:
        """The occupied cells as a planner's grid, the target's surroundings left out."""
        occupied = self.occupied.copy()
        p = self.params
        if target_w is not None:
            r = int(math.ceil(p.target_clear_m / p.cell_m))
            ix = int((target_w[0] + p.extent_m) / p.cell_m)
            iy = int((target_w[1] + p.extent_m) / p.cell_m)
            yy, xx = np.mgrid[iy - r : iy + r + 1, ix - r : ix + r + 1]
            ok = (yy >= 0) & (yy < self.n) & (xx >= 0) & (xx < self.n)
            centres = ((xx + 0.5) * p.cell_m - p.extent_m, (yy + 0.5) * p.cell_m - p.extent_m)
            near = ok & (np.hypot(centres[0] - target_w[0], centres[1] - target_w[1])
                         < p.target_clear_m)  # fmt: skip
            occupied[yy[near], xx[near]] = False
        return GridWindow(occupied, p.cell_m, (-p.extent_m, -p.extent_m))

    def may_stand(self, xy: FloatArray, yaw: float, target_w: FloatArray | None = None) -> bool:
        """Whether the robot may stand with its base at world ``xy`` [m] (2,) facing ``yaw``
        [rad]: no occupied cell meets its footprint (legs and trunk: ``body_front_m`` ahead of the
        base origin, ``body_rear_m`` behind it, ``body_half_width_m`` either side) grown by
        the margin ``margin_m``, the cells within ``target_clear_m`` of ``target_w`` [m] (the
        target's estimate) left out.

        The one test of a place to stand: the route's stances, the planner's way into them and
        the Search's vantage points all ask it."""
        return bool(self.may_stand_many(np.reshape(xy, (1, 2)), np.array([yaw]), target_w)[0])

    def may_stand_many(
        self, xy: FloatArray, yaw: FloatArray, target_w: FloatArray | None = None
    ) -> NDArray[np.bool_]:
        """:meth:`may_stand` for K places at once: world ``xy`` [m] (K, 2), ``yaw`` [rad] (K,);
        (K,) booleans. A cell meets the footprint when its centre, in the base frame, lies
        within the footprint with the margin and half a cell."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        yaw = np.asarray(yaw, dtype=np.float64).reshape(-1)
        p = self.params
        half = self._body_half + p.margin_m + 0.5 * p.cell_m
        centres = self._occupied_centres(xy.min(axis=0) - np.hypot(*half),
                                         xy.max(axis=0) + np.hypot(*half), target_w)  # fmt: skip
        if len(centres) == 0:
            return np.ones(len(xy), dtype=bool)
        rel = centres[None, :, :] - xy[:, None, :]  # (K, M, 2) [m]
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        along = np.abs(c * rel[..., 0] + s * rel[..., 1] - self._centre_x)
        across = np.abs(c * rel[..., 1] - s * rel[..., 0])
        return ~((along < half[0]) & (across < half[1])).any(axis=1)

    def _occupied_centres(
        self, lo: FloatArray, hi: FloatArray, target_w: FloatArray | None
    ) -> FloatArray:
        """Centres [m] (M, 2) of the occupied cells in the box ``lo``..``hi`` [m], those within
        ``target_clear_m`` of ``target_w`` left out."""
        p = self.params
        c0, r0 = np.clip(np.floor((lo + p.extent_m) / p.cell_m).astype(int), 0, self.n - 1)
        c1, r1 = np.clip(np.floor((hi + p.extent_m) / p.cell_m).astype(int), 0, self.n - 1)
        rows, cols = np.nonzero(self.evidence[r0 : r1 + 1, c0 : c1 + 1] >= p.occupied_evidence)
        centres = np.stack([(cols + c0 + 0.5) * p.cell_m - p.extent_m,
                            (rows + r0 + 0.5) * p.cell_m - p.extent_m], axis=1)  # fmt: skip
        if target_w is not None and len(centres):
            far = np.hypot(*(centres - np.asarray(target_w[:2])).T) >= p.target_clear_m
            centres = centres[far]
        return centres

    def segment_clear(
        self, a: FloatArray, b: FloatArray, yaw: float, target_w: FloatArray | None = None
    ) -> bool:
        """Whether the robot, facing ``yaw``, may stand (:meth:`may_stand`) everywhere on the
        straight walk from ``a`` to ``b`` [m] (2,) (sampled every half footprint width)."""
        length = float(np.hypot(b[0] - a[0], b[1] - a[1]))
        n = max(1, int(math.ceil(length / self._body_half[1])))
        return all(self.may_stand(a + (b - a) * (k / n), yaw, target_w) for k in range(n + 1))

    def sight_clear(
        self, a: FloatArray, b: FloatArray, radius: float, target_w: FloatArray | None = None
    ) -> bool:
        """Whether the floor strip ``radius`` [m] either side of the sight line from ``a`` to
        ``b`` [m] (2,) covers no occupied cell, the cells within ``target_clear_m`` of
        ``target_w`` (the object and its support) left out. A plan view: anything mapped
        between the camera and the object counts, however low."""
        d = np.asarray(b, dtype=np.float64) - a
        length = float(np.hypot(d[0], d[1]))
        if length < 1e-9:
            return True
        u = d / length
        n = np.array([-u[1], u[0]])
        step = 0.5 * self.params.cell_m
        s = np.arange(0.0, length + 1e-9, step)
        w = np.arange(-radius, radius + 1e-9, step)
        x = a[0] + np.add.outer(w * n[0], s * u[0]).ravel()
        y = a[1] + np.add.outer(w * n[1], s * u[1]).ravel()
        cells = self._cells(x, y)
        hit = (cells >= 0) & (self._flat[cells] >= self.params.occupied_evidence)
        if target_w is not None:
            hit &= np.hypot(x - target_w[0], y - target_w[1]) >= self.params.target_clear_m
        return not bool(hit.any())

    def footprint_hits(
        self, xy: FloatArray, yaw: float, target_w: FloatArray | None = None, dock: bool = False
    ) -> int:
        """How many of the footprint's sample points (with the margin) fall on occupied cells,
        the base at world ``xy`` [m] (2,) facing ``yaw`` [rad]; the points within
        ``target_clear_m`` of ``target_w`` [m] (the target's estimate) are not counted.
        ``dock``: the footprint with its front at ``dock_front_m`` (as the footprint where
        that is none).

        Nothing occupied in the square of cells the footprint can reach (most calls, away
        from everything) is 0 at once, without placing the samples."""
        if not self._any_occupied_near(xy):
            return 0
        c, s = math.cos(yaw), math.sin(yaw)
        fx, fy = self._dock_footprint if dock else self._footprint
        x, y = xy[0] + c * fx - s * fy, xy[1] + s * fx + c * fy
        cells = self._cells(x, y)
        hit = (cells >= 0) & (self._flat[cells] >= self.params.occupied_evidence)
        if target_w is not None:
            hit &= np.hypot(x - target_w[0], y - target_w[1]) >= self.params.target_clear_m
        return int(np.count_nonzero(hit))

    def _any_occupied_near(self, xy: FloatArray) -> bool:
        p, r = self.params, self._reach_cells
        ix = int(math.floor((xy[0] + p.extent_m) / p.cell_m))
        iy = int(math.floor((xy[1] + p.extent_m) / p.cell_m))
        near = self.evidence[max(iy - r, 0) : iy + r + 1, max(ix - r, 0) : ix + r + 1]
        return bool((near >= p.occupied_evidence).any())

    def clear_turn(
        self, xy: FloatArray, yaw: float, heading: float, target_w: FloatArray | None = None
    ) -> bool:
        """Whether the footprint, turned in place at world ``xy`` [m] from ``yaw`` to
        ``heading`` [rad] the shortest way (sampled every :data:`TURN_STEP`), covers no more
        occupied cells anywhere on the turn than it covers now (:meth:`footprint_hits`)."""
        turn = math.remainder(heading - yaw, math.tau)
        n = int(math.ceil(abs(turn) / TURN_STEP))
        if n == 0 or not self._any_occupied_near(xy):
            return True
        now = self.footprint_hits(xy, yaw, target_w)
        return all(self.footprint_hits(xy, yaw + turn * k / n, target_w) <= now
                   for k in range(1, n + 1))  # fmt: skip

    def away(self, xy: FloatArray, target_w: FloatArray | None = None) -> FloatArray | None:
        """The world direction (2,) from the occupied cells within the footprint's turning
        circle (:attr:`turn_radius`) about ``xy`` [m] towards ``xy``: the way to
        step before a turn; None when there are none."""
        r = self.turn_radius
        centres = self._occupied_centres(np.asarray(xy) - r, np.asarray(xy) + r, target_w)
        rel = np.asarray(xy) - centres
        d = np.hypot(rel[:, 0], rel[:, 1]) if len(centres) else np.zeros(0)
        near = (d < r) & (d > 0.0)
        if not near.any():
            return None
        v = (rel[near] / d[near, None] ** 2).sum(axis=0)  # the nearest cells weigh most
        norm = float(np.hypot(*v))
        return v / norm if norm > 0.0 else None

    def clear_walk(
        self,
        xy: FloatArray,
        yaw: float,
        v_forward: float,
        v_lateral: float,
        target_w: FloatArray | None = None,
        count: bool = True,
        dock: bool = False,
    ) -> tuple[float, float]:
        """The commanded base velocity (heading frame [m/s]) scaled down until the footprint,
        moved along it for ``horizon_s``, covers no more occupied cells than it covers now
        (the target's surroundings left out, :meth:`footprint_hits`; ``dock``: the docking
        footprint's front). ``count``: a slowed walk counts in :attr:`slowed_walks` (not when
        the guard is only asked)."""
        if v_forward == 0.0 and v_lateral == 0.0:
            return v_forward, v_lateral
        now = self.footprint_hits(xy, yaw, target_w, dock)
        c, s, h = math.cos(yaw), math.sin(yaw), self.params.horizon_s
        dx, dy = c * v_forward - s * v_lateral, s * v_forward + c * v_lateral
        for scale in _SCALES:
            ahead = np.array([xy[0] + scale * h * dx, xy[1] + scale * h * dy])
            if self.footprint_hits(ahead, yaw, target_w, dock) <= now:
                if scale < 1.0 and count:
                    self.slowed_walks += 1
                return scale * v_forward, scale * v_lateral
        if count:
            self.slowed_walks += 1
        return 0.0, 0.0


def _samples(front: float, rear: float, width: float, margin: float, cell: float) -> FloatArray:
    """Points covering a footprint ``front`` ahead of the base origin, ``rear`` behind it and
    ``width`` either side, grown by ``margin``, every half ``cell`` (base frame [m] (2, N))."""
    xs = np.arange(-rear - margin, front + margin + 1e-9, 0.5 * cell)
    ys = np.arange(-width - margin, width + margin + 1e-9, 0.5 * cell)
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()])
