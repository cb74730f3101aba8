"""Gripper: finger position targets from the desired pad opening.

The two slide fingers are MuJoCo position actuators with a force limit (``models/robot.xml``:
kp 2000 N/m, 40 N): a closing command that meets an object squeezes it with at most the force
limit, so "close" is simply ``opening = 0``. Each finger's joint value is the distance of its
pad face from the gripper centre, so each target is half the opening.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sag_app.control.references import GripperReference
from sag_app.robot.model import RobotModel

__all__ = ["GripperController"]

FloatArray = NDArray[np.float64]


class GripperController:
    """Finger position targets [m] (2,) (left, right), clipped to the actuator ctrlrange.

    Args:
        robot: the loaded robot (actuator ranges).
    """

    def __init__(self, robot: RobotModel) -> None:
        ctrlrange = robot.mj.actuator_ctrlrange[robot.index.gripper_act]
        self._lo = np.array(ctrlrange[:, 0])
        self._hi = np.array(ctrlrange[:, 1])
        self._bounds = tuple(zip(self._lo.tolist(), self._hi.tolist(), strict=True))

    def compute(self, ref: GripperReference, out: FloatArray) -> FloatArray:
        """Write both finger targets into ``out`` (2,) [m]."""
        half = 0.5 * ref.opening
        (lo0, hi0), (lo1, hi1) = self._bounds  # clip_into on floats, the two fingers
        out[:] = (max(min(half, hi0), lo0), max(min(half, hi1), lo1))
        return out
