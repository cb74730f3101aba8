"""The one input every controller layer reads in a tick (instead of positional arrays)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.state import RobotState

__all__ = ["ControlInput"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ControlInput:
    """What a layer sees in one tick: the measured state and the terms computed from it.

    Built once per tick by the whole-body controller (a single small object: the dynamics and
    the Horizontal Frame are the controller's long-lived buffers, updated in place before).

    Attributes:
        state: the frozen measured snapshot (``t`` [s], ``q`` (nq,), ``v`` (nv,), contacts).
        dyn: rigid-body terms updated at ``(state.q, state.v)``.
        hf: the Horizontal Frame updated from ``dyn``.
    """

    state: RobotState
    dyn: RobotDynamics
    hf: HorizontalFrame

    @property
    def t(self) -> float:
        """Simulation time of the state [s]."""
        return self.state.t

    @property
    def q(self) -> FloatArray:
        """Configuration (nq,), pinocchio conventions."""
        return self.state.q

    @property
    def v(self) -> FloatArray:
        """Generalised velocity (nv,), pinocchio conventions."""
        return self.state.v
