"""What kind of object a blob is, from its measured size: the grasp's last check.

The detector picks the target among blobs of its colour by their apparent size; a lone blob is
taken whatever its size (a bottle half behind a table's edge is still the bottle). Before the
open-loop reach, with the camera still and near, the grasp pose's frames measure the object:
its width (the mask's width times its depth) and its height (the blob's upper edge's height in
the world less its lower edge's, :attr:`~sag_app.vision.detector.Detection.z_top_w` and
``z_low_w``: an upright object's height whatever the camera's pitch). Each kind the robot
knows has a width range (a box's face to its diagonal, a mug with its handle hidden to its
handle across) and a height; the kind nearest on a log scale is what the robot sees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class KindShape:
    """A kind's size as the camera measures it.

    Attributes:
        name: the kind's name (``"bottle"``).
        width_m: the apparent width's range [m] (lo, hi) over the headings it may stand at.
        height_m: its height [m].
        square: its sides are flat faces a quarter turn apart (a box): the grasp comes square
            onto one (:attr:`~sag_app.vision.detector.Detection.face_yaw_w`).
    """

    name: str
    width_m: tuple[float, float]
    height_m: float
    square: bool = False

    def distance(self, width: float, height: float) -> float:
        """How far a measured ``width`` and ``height`` [m] are from this kind, on a log scale
        (0 inside the width range at the kind's height)."""
        lo, hi = self.width_m
        off = math.log(lo / width) if width < lo else math.log(width / hi) if width > hi else 0.0
        return off + abs(math.log(height / self.height_m))


def nearest_kind(shapes: Sequence[KindShape], width: float, height: float) -> KindShape:
    """The kind in ``shapes`` nearest a measured ``width`` and ``height`` [m]."""
    return min(shapes, key=lambda k: k.distance(width, height))
