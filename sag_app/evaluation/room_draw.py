"""One random room of a sweep's ``[room]`` table (:mod:`sag_app.evaluation.room_layout`):
the draws, in a fixed order from the run's generator, and the overrides' TOML text.

Every place is drawn with rejection against the footprints the world's validation checks
(:mod:`sag_app.sim.footprint`), so a drawn room is a valid world.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from sag_app.evaluation.bench import Values
from sag_app.sim.footprint import Footprint, Rect, overlap
from sag_app.sim.object_params import FLOOR, Colour, ObjectKind, ObjectSpec
from sag_app.sim.obstacle_params import ObstacleKind, ObstacleSpec, robot_start

if TYPE_CHECKING:
    from sag_app.evaluation.room_layout import RoomLayout

T = TypeVar("T", ObstacleSpec, ObjectSpec)


TABLE_DEPTH_M = (0.4, 0.6)  # along the line of sight [m]
TABLE_WIDTH_M = (0.6, 1.0)  # across it [m]
EDGE_GAP_M = 0.03  # the target's near side from the table's near edge [m]
TOP_MARGIN_M = 0.05  # a distractor on the table keeps this far inside its top [m]
BOX_SIDE_M = (0.3, 0.6)  # an obstacle box's length and width [m]
CYLINDER_RADIUS_M = (0.1, 0.25)  # [m]
OBSTACLE_HEIGHT_M = (0.4, 1.0)  # [m]
LATERAL_M = 0.6  # an obstacle's centre from the start-target line, at most [m]
#: the floor the robot grasps from, kept clear: a rectangle along the line of sight from
#: ``STANCE_NEAR_M`` to ``STANCE_FAR_M`` before the target, ``STANCE_HALF_WIDTH_M`` a side
STANCE_NEAR_M, STANCE_FAR_M, STANCE_HALF_WIDTH_M = 0.1, 1.6, 0.45
FLOOR_RING_M = (0.3, 1.2)  # a distractor on the floor: this far from the target [m]
TRIES = 40  # rejection draws per obstacle or distractor
ROUND = 4  # decimals of the drawn places and sizes


class Room:
    """One drawn room (the draws in a fixed order, all from ``rng``)."""

    def __init__(self, layout: RoomLayout, rng: np.random.Generator) -> None:
        self.rng = rng
        self.kind = layout.kinds[int(rng.integers(len(layout.kinds)))]
        self.colour = layout.colours[int(rng.integers(len(layout.colours)))]
        self.r, self.b, self.heading = (
            _r(rng.uniform(*rg)) for rg in (layout.radius, layout.bearing, layout.heading)
        )
        self.u = (math.cos(self.b), math.sin(self.b))
        on_floor = bool(rng.random() < layout.floor)
        self.top_m = 0.0 if on_floor else _r(rng.uniform(*layout.support_height))
        self.obstacles: list[ObstacleSpec] = []
        self.objects: list[ObjectSpec] = [self._target(on_floor)]
        self.stance = Rect(
            self._along((STANCE_NEAR_M + STANCE_FAR_M) / 2, self.side),
            ((STANCE_FAR_M - STANCE_NEAR_M) / 2, STANCE_HALF_WIDTH_M),
            self.b,
        )
        self.clear: list[Footprint] = [
            robot_start(self.heading),
            self.stance,
            *(o.footprint() for o in self.obstacles),
        ]
        self.clear.append(self.objects[0].footprint())
        for i in range(int(rng.integers(layout.obstacles[0], layout.obstacles[1] + 1))):
            self._place(self._obstacle, i, self.obstacles)
        self.same = bool(rng.random() < layout.same_colour) and layout.distractors[1] > 0
        lo = max(layout.distractors[0], 1) if self.same else layout.distractors[0]
        for i in range(int(rng.integers(lo, layout.distractors[1] + 1))):
            self._place(self._distractor, i, self.objects)

    def values(self, layout: RoomLayout) -> Values:
        """The run's ``room:`` columns."""
        return {
            "room:kind": float(layout.kinds.index(self.kind)),
            "room:colour": float(layout.colours.index(self.colour)),
            "room:support_height": self.top_m,
            "room:radius": self.r,
            "room:bearing": self.b,
            "room:heading": self.heading,
            "room:obstacles": float(len(self.obstacles) - (self.top_m > 0.0)),
            "room:distractors": float(len(self.objects) - 1),
            "room:same_colour": float(any(o.colour is self.colour for o in self.objects[1:])),
        }

    def _along(self, before_m: float, side_m: float = 0.0) -> tuple[float, float]:
        """The point ``before_m`` nearer the start than the target, ``side_m`` to its left."""
        d = self.r - before_m
        return (_r(d * self.u[0] - side_m * self.u[1]), _r(d * self.u[1] + side_m * self.u[0]))

    def _target(self, on_floor: bool) -> ObjectSpec:
        kind, rng = self.kind, self.rng
        yaw = _r(rng.uniform(-math.pi, math.pi))
        probe = ObjectSpec(name="target", kind=kind, yaw=yaw)
        self.side = 0.0
        if on_floor:
            return ObjectSpec(
                name="target", kind=kind, colour=self.colour, yaw=yaw, pos=self._along(0.0)
            )
        depth, width = _r(rng.uniform(*TABLE_DEPTH_M)), _r(rng.uniform(*TABLE_WIDTH_M))
        reach = _reach(probe.footprint())
        self.side = side = _r(rng.uniform(-1.0, 1.0) * (width / 2 - reach - TOP_MARGIN_M))
        centre = self._along(-(depth / 2 - reach - EDGE_GAP_M), side)
        self.obstacles.append(
            ObstacleSpec(
                name="table",
                kind=ObstacleKind.BOX,
                pos=centre,
                size=(depth, width, self.top_m),
                yaw=_r(self.b),
                colour=(0.45, 0.33, 0.22),
            )
        )
        return ObjectSpec(
            name="target",
            kind=kind,
            colour=self.colour,
            yaw=yaw,
            pos=self._along(0.0, side),
            support="table",
        )

    def _obstacle(self, i: int) -> ObstacleSpec:
        rng = self.rng
        t, side = rng.uniform(0.0, 1.0), rng.uniform(-LATERAL_M, LATERAL_M)
        pos = self._along(_r(t * self.r), _r(side))
        height = _r(rng.uniform(*OBSTACLE_HEIGHT_M))
        if rng.random() < 0.5:
            size = (_r(rng.uniform(*BOX_SIDE_M)), _r(rng.uniform(*BOX_SIDE_M)), height)
            return ObstacleSpec(
                name=f"obstacle{i}",
                kind=ObstacleKind.BOX,
                pos=pos,
                size=size,
                yaw=_r(rng.uniform(-math.pi, math.pi)),
            )
        return ObstacleSpec(
            name=f"obstacle{i}",
            kind=ObstacleKind.CYLINDER,
            pos=pos,
            radius=_r(rng.uniform(*CYLINDER_RADIUS_M)),
            height=height,
        )

    def _distractor(self, i: int) -> ObjectSpec:
        rng = self.rng
        kinds = [k for k in ObjectKind if not (i == 0 and self.same and k is self.kind)]
        colours = [c for c in Colour if (c is self.colour) == (i == 0 and self.same)]
        kind, colour = (
            kinds[int(rng.integers(len(kinds)))],
            colours[int(rng.integers(len(colours)))],
        )
        yaw = _r(rng.uniform(-math.pi, math.pi))
        table = self.obstacles[0] if self.top_m > 0.0 else None
        if table is not None and rng.random() < 0.5:
            fp = table.footprint()
            assert isinstance(fp, Rect)
            reach = _reach(ObjectSpec(name="d", kind=kind, yaw=yaw).footprint())
            x, y = (rng.uniform(-1.0, 1.0) * (h - reach - TOP_MARGIN_M) for h in fp.half)
            (ux, uy), (vx, vy) = fp.axes()
            pos = (_r(fp.centre[0] + x * ux + y * vx), _r(fp.centre[1] + x * uy + y * vy))
            return ObjectSpec(
                name=f"distractor{i}", kind=kind, colour=colour, yaw=yaw, pos=pos, support="table"
            )
        d, a = rng.uniform(*FLOOR_RING_M), rng.uniform(-math.pi, math.pi)
        target = self.objects[0].pos
        pos = (_r(target[0] + d * math.cos(a)), _r(target[1] + d * math.sin(a)))
        return ObjectSpec(name=f"distractor{i}", kind=kind, colour=colour, yaw=yaw, pos=pos)

    def _place(self, draw: Callable[[int], T], i: int, into: list[T]) -> None:
        """Draw thing ``i`` until it overlaps nothing placed (at most TRIES times), keep it."""
        for _ in range(TRIES):
            thing = draw(i)
            mine = thing.footprint()
            others = self._keep_clear(thing)
            if not any(overlap(mine, other) for other in others):
                into.append(thing)
                self.clear.append(mine)
                return

    def _keep_clear(self, thing: Any) -> Sequence[Footprint]:
        """What ``thing`` must not overlap: everything, but an object on the table only the
        objects (the table holds it)."""
        if isinstance(thing, ObjectSpec) and thing.support != FLOOR:
            return [o.footprint() for o in self.objects]
        return self.clear


def _reach(fp: Footprint) -> float:
    """How far a footprint reaches from its centre [m]."""
    return math.hypot(*fp.half) if isinstance(fp, Rect) else fp.radius


def _r(value: float) -> float:
    return round(float(value), ROUND)


def inline(spec: ObstacleSpec | ObjectSpec) -> str:
    """The spec as a TOML inline table (its set fields only)."""
    fields = []
    for name in ("name", "kind", "pos", "support", "size", "yaw", "radius", "height", "colour"):
        value = getattr(spec, name, None)
        if value is None or (name == "support" and value == FLOOR):
            continue
        if isinstance(spec, ObjectSpec) and name == "size":
            continue  # the kind's default
        fields.append(f"{name}={_toml(value)}")
    return "{" + ", ".join(fields) + "}"


def _toml(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, ObjectKind | ObstacleKind | Colour):
        return f'"{value.value}"'
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return f"{value:.6g}"
