"""Footprints on the floor: rotated rectangles and discs, and whether two overlap.

The scenario's checks use them to keep obstacles off where the robot, the stools and the
people stand (:mod:`sag_app.sim.obstacle_params`); the world builder makes an obstacle's
geom from its footprint. Ground truth of the world: the robot never reads them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_EPS_M = 1e-9  # footprints that only touch do not overlap [m]


@dataclass(frozen=True)
class Rect:
    """A rectangle on the floor.

    Attributes:
        centre: x, y [m].
        half: half extents along its own x (``yaw`` from the world's x) and y [m].
        yaw: [rad].
    """

    centre: tuple[float, float]
    half: tuple[float, float]
    yaw: float = 0.0

    def corners(self) -> list[tuple[float, float]]:
        """The four corners in the world [m], counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.half
        local = ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))
        return [(self.centre[0] + c * x - s * y, self.centre[1] + s * x + c * y) for x, y in local]

    def axes(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Its own x and y axes in the world (unit vectors)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c, s), (-s, c)


@dataclass(frozen=True)
class Disc:
    """A disc on the floor: ``centre`` x, y [m], ``radius`` [m]."""

    centre: tuple[float, float]
    radius: float


Footprint = Rect | Disc


def overlap(a: Footprint, b: Footprint) -> bool:
    """Whether the interiors of two footprints overlap (touching is not overlapping)."""
    if isinstance(a, Rect):
        return _rect_rect(a, b) if isinstance(b, Rect) else _rect_disc(a, b)
    if isinstance(b, Rect):
        return _rect_disc(b, a)
    return math.dist(a.centre, b.centre) < a.radius + b.radius - _EPS_M


def _rect_disc(r: Rect, d: Disc) -> bool:
    """The disc's centre in the rectangle's frame, clamped to it, is closer than the radius."""
    (ux, uy), (vx, vy) = r.axes()
    dx, dy = d.centre[0] - r.centre[0], d.centre[1] - r.centre[1]
    x, y = dx * ux + dy * uy, dx * vx + dy * vy
    nearest = (max(-r.half[0], min(r.half[0], x)), max(-r.half[1], min(r.half[1], y)))
    return math.dist((x, y), nearest) < d.radius - _EPS_M


def _rect_rect(a: Rect, b: Rect) -> bool:
    """Separating axes: the two overlap unless their projections on an edge's normal part."""
    ca, cb = a.corners(), b.corners()
    for ax, ay in (*a.axes(), *b.axes()):
        pa = [x * ax + y * ay for x, y in ca]
        pb = [x * ax + y * ay for x, y in cb]
        if max(pa) <= min(pb) + _EPS_M or max(pb) <= min(pa) + _EPS_M:
            return False
    return True
