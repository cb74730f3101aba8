"""A sweep file's ``[room]`` table: a random room around the target, drawn per run.

The target (a kind and a colour drawn from ``kinds`` and ``colours``) stands at a distance
``radius`` [m] and a bearing ``bearing`` [rad] from the robot's start (the origin; bearing from
the world x axis), the robot heading ``heading`` [rad]. In a share ``floor`` of the runs it
stands on the floor, in the others at the near edge of a table (a box obstacle, its width
square to the line of sight) whose top is drawn in ``support_height`` [m].

Between ``obstacles`` = [LO, HI] boxes and cylinders stand near the line from the start to the
target (their centres within ``LATERAL_M`` of it, between the two; the figures in
:mod:`sag_app.evaluation.room_draw`), and ``distractors`` = [LO,
HI] objects stand on the target's table or on the floor near it. In a share ``same_colour`` of
the runs one distractor has the target's colour and another kind; the others have another
colour. Nothing overlaps the robot's start, the target or its table, the floor the robot
grasps from (``STANCE_*``) or anything else: each place is drawn with rejection, at most
``TRIES`` times from the run's generator, and an obstacle or distractor that finds no place
is left out (the values count what stands).

The run's values hold ``room:kind`` and ``room:colour`` (indices in ``kinds`` and
``colours``), ``room:support_height`` [m] (0: the floor), ``room:radius`` [m],
``room:bearing`` [rad], ``room:heading`` [rad], ``room:obstacles``, ``room:distractors`` and
``room:same_colour`` (1 when a distractor has the target's colour, else 0).
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from sag_app.errors import ConfigError
from sag_app.evaluation.bench import Values
from sag_app.evaluation.room_draw import Room, inline
from sag_app.sim.object_params import Colour, ObjectKind

#: the target's least distance from the start: the start's far corner (0.94 m) and a mug
MIN_RADIUS_M = 1.1


@dataclass(frozen=True)
class RoomLayout:
    """Draws one room (``world.obstacles``, ``world.objects``, ``target``, the heading).

    Attributes:
        kinds, colours: the target's kind and colour are drawn from these.
        radius, bearing, heading, support_height: ``(LO, HI)`` ranges, drawn uniformly.
        floor, same_colour: shares of the runs in [0, 1].
        obstacles, distractors: ``(LO, HI)`` counts, drawn uniformly (both included).
    """

    kinds: tuple[ObjectKind, ...]
    colours: tuple[Colour, ...]
    radius: tuple[float, float]
    bearing: tuple[float, float]
    heading: tuple[float, float]
    support_height: tuple[float, float]
    floor: float
    obstacles: tuple[int, int]
    distractors: tuple[int, int]
    same_colour: float

    def __post_init__(self) -> None:
        if not self.kinds or not self.colours:
            raise ConfigError("room: kinds and colours need at least one each")
        for name in ("radius", "bearing", "heading", "support_height", "obstacles", "distractors"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ConfigError(f"room: {name} LO must not exceed HI, got {(lo, hi)}")
        if self.radius[0] < MIN_RADIUS_M:
            raise ConfigError(f"room: radius must be >= {MIN_RADIUS_M} m, got {self.radius}")
        if not (0.01 <= self.support_height[0] and self.support_height[1] <= 1.2):
            raise ConfigError(
                f"room: support_height must lie in [0.01, 1.2] m, got {self.support_height}"
            )
        if self.obstacles[0] < 0 or self.distractors[0] < 0:
            raise ConfigError("room: obstacles and distractors are counts >= 0")
        for name in ("floor", "same_colour"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"room: {name} is a share in [0, 1], got {getattr(self, name)}")

    def overrides(self) -> tuple[str, ...]:
        """The fixed overrides every run needs: no stool, no ``world.bottle``."""
        return ("world.stool.enabled=false", "world.bottle.enabled=false")

    def sample(self, rng: np.random.Generator) -> tuple[tuple[str, ...], Values]:
        """The heading, target, obstacles and objects overrides and the drawn values."""
        room = Room(self, rng)
        texts = (
            f"world.robot_yaw={room.heading:.6g}",
            f'target={{kind="{room.kind.value}", colour="{room.colour.value}"}}',
            "world.obstacles=[" + ", ".join(inline(o) for o in room.obstacles) + "]",
            "world.objects=[" + ", ".join(inline(o) for o in room.objects) + "]",
        )
        return texts, room.values(self)


ROOM_KEYS = (
    "kinds",
    "colours",
    "radius",
    "bearing",
    "heading",
    "floor",
    "support_height",
    "obstacles",
    "distractors",
    "same_colour",
)
_DEFAULTS: dict[str, Any] = {
    "kinds": [k.value for k in ObjectKind],
    "colours": [c.value for c in Colour],
    "radius": [1.2, 4.0],
    "bearing": [-math.pi, math.pi],
    "heading": [-math.pi, math.pi],
    "floor": 0.2,
    "support_height": [0.05, 1.2],
    "obstacles": [0, 4],
    "distractors": [0, 3],
    "same_colour": 1.0 / 3.0,
}


def room_layout(where: str, table: Mapping[str, Any]) -> RoomLayout:
    """Validate a ``[room]`` table; errors name ``where`` (file:line) and the key."""
    unknown = sorted(set(table) - set(ROOM_KEYS))
    if unknown:
        raise ConfigError(f"{where}: unknown room key(s) {unknown}; valid: {list(ROOM_KEYS)}")
    spec = {**_DEFAULTS, **table}
    try:
        return RoomLayout(
            kinds=_choices(spec["kinds"], ObjectKind, "kinds"),
            colours=_choices(spec["colours"], Colour, "colours"),
            **{
                k: _pair(spec[k], k, float)
                for k in ("radius", "bearing", "heading", "support_height")
            },
            floor=_share(spec["floor"], "floor"),
            same_colour=_share(spec["same_colour"], "same_colour"),
            obstacles=_pair(spec["obstacles"], "obstacles", int),
            distractors=_pair(spec["distractors"], "distractors", int),
        )
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _choices(value: Any, enum: Any, key: str) -> tuple[Any, ...]:
    valid = [e.value for e in enum]
    if not isinstance(value, list) or not value or any(v not in valid for v in value):
        raise ConfigError(f"room: {key} must be a non-empty list of {valid}, got {value!r}")
    return tuple(enum(v) for v in value)


def _pair(value: Any, key: str, number: type) -> Any:
    kinds = (int,) if number is int else (int, float)
    ok = isinstance(value, list) and len(value) == 2
    if not ok or any(isinstance(v, bool) or not isinstance(v, kinds) for v in value):
        raise ConfigError(f"room: {key} must be [LO, HI] ({number.__name__}s), got {value!r}")
    return number(value[0]), number(value[1])


def _share(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"room: {key} must be a number in [0, 1], got {value!r}")
    return float(value)
