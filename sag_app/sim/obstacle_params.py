"""Obstacles of a scenario's world (``[[world.obstacles]]``): boxes, cylinders and walls.

Each stands on the floor: static (welded to the world) unless it has a ``mass``, then a free
body a shove can move. The world builder (:func:`sag_app.sim.world.build_world`) makes each
one a body and a geom named after it; :func:`obstacle_in_the_way` keeps them off where the
robot starts and the stools and people stand. Ground truth: the robot never reads them, it
maps what its depth camera sees (:mod:`sag_app.mission.obstacle_map`).
"""

from __future__ import annotations

import enum
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TypeVar

from sag_app.config import param
from sag_app.errors import ConfigError
from sag_app.sim.element_names import name_error
from sag_app.sim.footprint import Disc, Footprint, Rect, overlap

T = TypeVar("T")


class ObstacleKind(enum.Enum):
    """An obstacle's shape."""

    BOX = "box"  # pos, size = [length, width, height], yaw
    CYLINDER = "cylinder"  # pos, radius, height
    WALL = "wall"  # start, end, height, thickness


#: the shape keys each kind needs
NEEDS: dict[ObstacleKind, tuple[str, ...]] = {
    ObstacleKind.BOX: ("pos", "size"),
    ObstacleKind.CYLINDER: ("pos", "radius", "height"),
    ObstacleKind.WALL: ("start", "end"),
}
#: the shape keys a kind may leave out, and their defaults
DEFAULTS: dict[ObstacleKind, dict[str, float]] = {
    ObstacleKind.BOX: {"yaw": 0.0},
    ObstacleKind.CYLINDER: {},
    ObstacleKind.WALL: {"height": 1.0, "thickness": 0.1},
}
SHAPE_KEYS = ("pos", "size", "yaw", "radius", "height", "start", "end", "thickness")
#: a warm grey: not blue, the colour the target detector segments
DEFAULT_COLOUR = (0.55, 0.5, 0.45)
MIN_WALL_LENGTH_M = 0.01
_PATCH_NAME = re.compile(r"slip_patch[0-9]+")  # the world builder's slip-patch geoms

#: the robot's start kept clear: 1.6 m x 1.0 m centred at the origin, turned by robot_yaw
ROBOT_START_HALF_M = (0.8, 0.5)
STOOL_RADIUS_M = 0.2  # a stool's foot (models/props/stool.xml)
PERSON_RADIUS_M = 0.2  # a person's torso (0.17 m, models/props/person.xml) and a margin


@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle (a ``[[world.obstacles]]`` table); its shape keys depend on ``kind``.

    A box has ``pos``, ``size`` and ``yaw`` (default 0); a cylinder ``pos``, ``radius`` and
    ``height``; a wall ``start``, ``end``, ``height`` (default 1.0) and ``thickness`` (default
    0.1). A shape key of another kind is an error. Without ``mass`` it is static (welded to the
    world), with it a free body resting on the floor.
    """

    name: str = param(
        "", doc="required, unique: a letter, then letters, digits or _ (names its body, geom)"
    )
    kind: ObstacleKind = param(ObstacleKind.BOX)
    pos: tuple[float, float] | None = param(
        None, lo=-50.0, hi=50.0, doc="box, cylinder (required): centre on the floor x, y [m]"
    )
    size: tuple[float, float, float] | None = param(
        None, lo=0.01, hi=10.0, doc="box (required): length (along yaw), width, height [m]"
    )
    yaw: float | None = param(
        None, lo=-3.1416, hi=3.1416, doc="box: heading of its length [rad]; none: 0"
    )
    radius: float | None = param(None, lo=0.01, hi=5.0, doc="cylinder (required) [m]")
    height: float | None = param(
        None, lo=0.01, hi=5.0, doc="cylinder (required), wall (none: 1.0) [m]"
    )
    start: tuple[float, float] | None = param(
        None, lo=-50.0, hi=50.0, doc="wall (required): one end of its centre line x, y [m]"
    )
    end: tuple[float, float] | None = param(
        None, lo=-50.0, hi=50.0, doc="wall (required): the other end x, y [m]"
    )
    thickness: float | None = param(None, lo=0.01, hi=1.0, doc="wall [m]; none: 0.1")
    colour: tuple[float, float, float] = param(
        DEFAULT_COLOUR, lo=0.0, hi=1.0, doc="RGB 0..1 (blue is what the target detector sees)"
    )
    mass: float | None = param(
        None, lo=0.01, hi=1000.0, doc="[kg]; none: static (welded to the world), else free"
    )
    friction: float = param(0.8, lo=0.05, hi=3.0, doc="sliding friction of its contacts")

    def __post_init__(self) -> None:
        error = name_error(self.name, "an obstacle") if self.name else "an obstacle needs a name"
        if error is None and _PATCH_NAME.fullmatch(self.name):
            error = f"name {self.name!r} is a slip patch's geom"
        if error is not None:
            raise ConfigError(error)
        self._check_shape_keys()
        for key, value in DEFAULTS[self.kind].items():
            if getattr(self, key) is None:
                object.__setattr__(self, key, value)
        if self.kind is ObstacleKind.WALL:
            length = math.dist(_given(self.start), _given(self.end))
            if length < MIN_WALL_LENGTH_M:
                raise ConfigError(
                    f"obstacle {self.name!r}: start and end are {length:.3f} m apart "
                    f"(a wall is at least {MIN_WALL_LENGTH_M} m long)"
                )

    def _check_shape_keys(self) -> None:
        kind = self.kind.value
        own = NEEDS[self.kind] + tuple(DEFAULTS[self.kind])
        has = f"a {kind} has {', '.join(own)}"
        missing = [k for k in NEEDS[self.kind] if getattr(self, k) is None]
        if missing:
            raise ConfigError(
                f"obstacle {self.name!r}: a {kind} needs {', '.join(missing)} ({has})"
            )
        foreign = [k for k in SHAPE_KEYS if k not in own and getattr(self, k) is not None]
        if foreign:
            raise ConfigError(f"obstacle {self.name!r}: {foreign[0]} is not a {kind} key ({has})")

    @property
    def top_m(self) -> float:
        """Its height above the floor [m]."""
        return _given(self.size)[2] if self.kind is ObstacleKind.BOX else _given(self.height)

    def footprint(self) -> Footprint:
        """What it covers of the floor: a disc (cylinder) or a rectangle (box, wall)."""
        if self.kind is ObstacleKind.CYLINDER:
            return Disc(_given(self.pos), _given(self.radius))
        if self.kind is ObstacleKind.BOX:
            length, width, _ = _given(self.size)
            return Rect(_given(self.pos), (length / 2, width / 2), _given(self.yaw))
        (x0, y0), (x1, y1) = _given(self.start), _given(self.end)
        half = (math.hypot(x1 - x0, y1 - y0) / 2, _given(self.thickness) / 2)
        return Rect(((x0 + x1) / 2, (y0 + y1) / 2), half, math.atan2(y1 - y0, x1 - x0))


def _given(value: T | None) -> T:
    """A shape key that :meth:`ObstacleSpec.__post_init__` made sure is set."""
    if value is None:
        raise AssertionError("a shape key of the obstacle's kind is unset")
    return value


def robot_start(yaw: float) -> Rect:
    """The floor kept clear around the robot's start (at the origin, heading ``yaw`` [rad])."""
    return Rect((0.0, 0.0), ROBOT_START_HALF_M, yaw)


def obstacle_in_the_way(
    obstacles: Sequence[ObstacleSpec], keep_clear: Mapping[str, Footprint]
) -> str | None:
    """Why the first obstacle that overlaps a footprint of ``keep_clear`` may not stand there
    (naming both), or None when none does.

    Args:
        obstacles: the world's obstacles.
        keep_clear: what must stay clear, by a description (``"world.stool"``).
    """
    for i, obstacle in enumerate(obstacles):
        mine = obstacle.footprint()
        for what, other in keep_clear.items():
            if overlap(mine, other):
                return (
                    f"obstacles[{i}] {obstacle.name!r} ({describe(mine)}) overlaps {what} "
                    f"({describe(other)}); keep obstacles clear of it"
                )
    return None


def describe(fp: Footprint) -> str:
    """A footprint in words, for messages."""
    x, y = fp.centre
    if isinstance(fp, Disc):
        return f"radius {fp.radius:g} m at [{x:g}, {y:g}]"
    length, width = 2 * fp.half[0], 2 * fp.half[1]
    return f"{length:g} m x {width:g} m at [{x:g}, {y:g}], yaw {fp.yaw:.3g} rad"
