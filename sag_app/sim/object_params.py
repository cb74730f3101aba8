"""Graspable objects of a scenario's world (``[[world.objects]]``) and the task's target.

An object has a kind (bottle, can, box, mug), a size, a colour, a mass and a friction, and
stands on a support: the floor, the stool (``world.stool``) or the top of a box or cylinder
obstacle (a table, a shelf). The world builder (:func:`sag_app.sim.objects.add_object`) makes
each one a free body named after it.

The target (the scenario's top-level ``target``) is what the robot is told to look for: a
kind and a colour, nothing of where it is. The detector's colour range comes from the colour
(:meth:`Colour.hsv_range`) and its size cue from the kind's nominal size
(:data:`NOMINAL_SIZE_M`), the same for every world.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from sag_app.config import param
from sag_app.errors import ConfigError
from sag_app.sim.element_names import name_error
from sag_app.sim.footprint import Disc, Footprint, Rect
from sag_app.vision.detector import DetectorConfig
from sag_app.vision.kinds import KindShape


class ObjectKind(enum.Enum):
    """An object's shape."""

    BOTTLE = "bottle"  # size = [diameter, height]: a body and a neck (models/props/bottle.xml)
    CAN = "can"  # size = [diameter, height]: one cylinder
    BOX = "box"  # size = [length, width, height], turned by yaw
    MUG = "mug"  # size = [diameter, height]: a cylinder and a handle on its +x side


class Colour(enum.Enum):
    """An object's colour: its rendered RGB and the HSV range that segments it."""

    BLUE = "blue"
    RED = "red"
    GREEN = "green"
    YELLOW = "yellow"

    @property
    def rgb(self) -> tuple[float, float, float]:
        """Rendered colour, RGB 0..1."""
        return _RGB[self]

    def hsv_range(self) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
        """OpenCV HSV bounds (H in [0, 180)) that segment this colour under the scene's light
        and none of the others (nor the grey obstacles, the brown stool, the robot)."""
        return _HSV[self]


_RGB = {
    Colour.BLUE: (0.05, 0.2, 0.9),  # models/props/bottle.xml
    Colour.RED: (0.85, 0.12, 0.05),  # hue 5 deg: above 0, where the range does not wrap
    Colour.GREEN: (0.1, 0.7, 0.2),
    Colour.YELLOW: (0.9, 0.8, 0.1),
}
_HSV = {
    Colour.BLUE: ((100, 120, 40), (135, 255, 255)),  # the paper's blue target (the default)
    Colour.RED: ((0, 150, 40), (6, 255, 255)),
    Colour.GREEN: ((50, 120, 40), (80, 255, 255)),
    Colour.YELLOW: ((20, 120, 40), (34, 255, 255)),
}

#: each kind's nominal size (``size``'s default) [m]
DEFAULT_SIZE_M: dict[ObjectKind, tuple[float, ...]] = {
    ObjectKind.BOTTLE: (0.07, 0.235),  # a 0.5 L PET bottle (robot_facts.md §6)
    ObjectKind.CAN: (0.066, 0.122),  # a 355 mL drink can
    ObjectKind.BOX: (0.06, 0.06, 0.15),  # a small carton
    ObjectKind.MUG: (0.075, 0.095),  # a small mug (its handle sticks out 0.03 m)
}
DEFAULT_MASS_KG = {
    ObjectKind.BOTTLE: 0.52,  # full (robot_facts.md §6)
    ObjectKind.CAN: 0.37,  # full
    ObjectKind.BOX: 0.25,
    ObjectKind.MUG: 0.30,  # ceramic, empty
}
DEFAULT_FRICTION = {
    ObjectKind.BOTTLE: 0.9,
    ObjectKind.CAN: 0.8,
    ObjectKind.BOX: 0.9,
    ObjectKind.MUG: 0.8,
}
MUG_HANDLE_M = (0.03, 0.012, 0.06)  # how far the handle sticks out, its thickness, height [m]

#: what the detector's size cue expects of each kind: apparent width and height [m] seen from
#: the side, a mug with its handle and a box from a heading it does not know: a square prism
#: ``a`` wide shows ``a (|cos| + |sin|)`` of its heading, ``4 a / pi`` on the mean
NOMINAL_SIZE_M: dict[ObjectKind, tuple[float, float]] = {
    ObjectKind.BOTTLE: (0.07, 0.235),  # DEFAULT_SIZE_M's (and DetectorConfig's default)
    ObjectKind.CAN: (0.066, 0.122),
    ObjectKind.BOX: (4.0 / math.pi * DEFAULT_SIZE_M[ObjectKind.BOX][0], 0.15),
    ObjectKind.MUG: (DEFAULT_SIZE_M[ObjectKind.MUG][0] + MUG_HANDLE_M[0], 0.095),
}


def _shape(kind: ObjectKind) -> KindShape:
    """The kind's nominal size as the camera measures it (:mod:`sag_app.vision.kinds`)."""
    size = DEFAULT_SIZE_M[kind]
    if kind is ObjectKind.BOX:
        return KindShape(
            kind.value, (min(size[:2]), math.hypot(size[0], size[1])), size[2], square=True
        )
    if kind is ObjectKind.MUG:
        return KindShape(kind.value, (size[0], size[0] + MUG_HANDLE_M[0]), size[1])
    return KindShape(kind.value, (size[0], size[0]), size[1])


#: every kind the robot knows, for the grasp's check of what it is about to take
KIND_SHAPES: tuple[KindShape, ...] = tuple(_shape(k) for k in ObjectKind)

#: the pads' stroke (models/robot.xml: two fingers, 0..0.0425 m each) [m] ...
GRIPPER_STROKE_M = 0.085
#: ... less the margin the open pads keep on each side of an object: the widest target [m]
GRASP_MARGIN_M = 0.0025
GRASP_WIDTH_MAX_M = GRIPPER_STROKE_M - 2 * GRASP_MARGIN_M

FLOOR = "floor"
STOOL = "stool"


@dataclass(frozen=True)
class TargetParams:
    """What the robot is told to look for (the task): a kind and a colour, no place."""

    kind: ObjectKind = param(ObjectKind.BOTTLE)
    colour: Colour = param(Colour.BLUE)


def detector_config(target: TargetParams) -> DetectorConfig:
    """The detector for the target: its colour's HSV range, its kind's nominal size as the
    size cue, a box's faces measured (the other thresholds the defaults), the same for every
    world."""
    low, high = target.colour.hsv_range()
    return DetectorConfig(
        hsv_low=low,
        hsv_high=high,
        target_size_m=NOMINAL_SIZE_M[target.kind],
        faces=_shape(target.kind).square,
    )


@dataclass(frozen=True)
class ObjectSpec:
    """One graspable object (a ``[[world.objects]]`` table), a free body.

    ``size`` has two numbers (diameter, height) for a bottle, can or mug and three (length,
    width, height) for a box; its default, ``mass`` and ``friction`` are the kind's.
    """

    name: str = param(
        "", doc="required, unique: a letter, then letters, digits or _ (names its body, geoms)"
    )
    kind: ObjectKind = param(ObjectKind.BOTTLE)
    pos: tuple[float, float] = param(
        (2.0, 0.0), lo=-50.0, hi=50.0, doc="centre of its bottom x, y [m]"
    )
    support: str = param(
        FLOOR, doc="'floor', 'stool' (world.stool) or a box or cylinder obstacle's name"
    )
    size: tuple[float, ...] | None = param(
        None,
        lo=0.01,
        hi=0.5,
        doc="diameter, height; a box: length, width, height [m]; none: the kind's",
    )
    yaw: float = param(
        0.0, lo=-3.1416, hi=3.1416, doc="heading [rad] (a box's length, a mug's handle)"
    )
    colour: Colour = param(Colour.BLUE)
    mass: float | None = param(None, lo=0.01, hi=5.0, doc="[kg]; none: the kind's")
    friction: float | None = param(None, lo=0.1, hi=2.0, doc="sliding friction; none: the kind's")

    def __post_init__(self) -> None:
        error = name_error(self.name, "an object") if self.name else "an object needs a name"
        if error is not None:
            raise ConfigError(error)
        size = self.size if self.size is not None else DEFAULT_SIZE_M[self.kind]
        wanted = len(DEFAULT_SIZE_M[self.kind])
        if len(size) != wanted:
            what = "length, width, height" if wanted == 3 else "diameter, height"
            raise ConfigError(
                f"object {self.name!r}: a {self.kind.value}'s size is {wanted} numbers ({what})"
            )
        object.__setattr__(self, "size", tuple(float(s) for s in size))
        if self.mass is None:
            object.__setattr__(self, "mass", DEFAULT_MASS_KG[self.kind])
        if self.friction is None:
            object.__setattr__(self, "friction", DEFAULT_FRICTION[self.kind])

    @property
    def dims(self) -> tuple[float, ...]:
        """``size``, set by :meth:`__post_init__` [m]."""
        assert self.size is not None
        return self.size

    @property
    def height_m(self) -> float:
        """Its height [m]."""
        return self.dims[-1]

    @property
    def grasp_width_m(self) -> float:
        """The width the pads close on [m]: the diameter, or a box's narrower side."""
        return min(self.dims[0], self.dims[1]) if self.kind is ObjectKind.BOX else self.dims[0]

    def footprint(self) -> Footprint:
        """What it covers of its support (a mug's handle included in a disc around it)."""
        if self.kind is ObjectKind.BOX:
            length, width, _ = self.dims
            return Rect(self.pos, (length / 2, width / 2), self.yaw)
        extra = MUG_HANDLE_M[0] if self.kind is ObjectKind.MUG else 0.0
        return Disc(self.pos, self.dims[0] / 2 + extra)

    def matches(self, target: TargetParams) -> bool:
        """Whether it is what the task asks for."""
        return self.kind is target.kind and self.colour is target.colour


def inside(inner: Footprint, outer: Footprint) -> bool:
    """Whether ``inner`` lies within ``outer`` (tested at its corners or 16 rim points)."""
    return all(_point_in(p, outer) for p in _outline(inner))


def _outline(fp: Footprint) -> list[tuple[float, float]]:
    if isinstance(fp, Rect):
        return fp.corners()
    x, y = fp.centre
    return [
        (x + fp.radius * math.cos(k * math.pi / 8), y + fp.radius * math.sin(k * math.pi / 8))
        for k in range(16)
    ]


def _point_in(p: tuple[float, float], fp: Footprint) -> bool:
    dx, dy = p[0] - fp.centre[0], p[1] - fp.centre[1]
    if isinstance(fp, Disc):
        return dx * dx + dy * dy <= fp.radius * fp.radius + 1e-9
    (ux, uy), (vx, vy) = fp.axes()
    return (
        abs(dx * ux + dy * uy) <= fp.half[0] + 1e-9 and abs(dx * vx + dy * vy) <= fp.half[1] + 1e-9
    )
