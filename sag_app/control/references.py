"""References: the only interface between the behaviour tree (writer) and the controllers (reader).

Each part is a frozen dataclass; a writer replaces a whole part at once (``refs.base =
replace(refs.base, v_forward=0.3)``), so the 1 kHz controller always reads a consistent value
even when the tree ticks on another thread (realtime mode).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def _vec3(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> FloatArray:
    return np.array([x, y, z], dtype=np.float64)


class GaitMode(enum.Enum):
    """What the legs do."""

    STAND = "stand"
    TROT = "trot"


class WristMode(enum.Enum):
    """Which law drives the wrist joints J5-J7 (paper Sec. II-D)."""

    HOLD = "hold"  # joint impedance (eq. 8) on a fixed q_wr_d
    CARTESIAN = "cartesian"  # end-effector Cartesian impedance (eq. 7), used while searching
    IBVS = "ibvs"  # joint impedance (eq. 8) on the IBVS-integrated references (eq. 13)
    LOOK = "look"  # joint impedance (eq. 8) on a look-at servo's references (searching)
    REACH = "reach"  # open-loop reach to a grasp pose (vision off)


@dataclass(frozen=True)
class BaseReference:
    """Base motion command, velocities in the yaw-aligned (Horizontal) frame.

    Attributes:
        gait: stand or trot.
        v_forward: forward velocity [m/s].
        v_lateral: lateral velocity, positive to the left [m/s].
        yaw_rate: yaw rate [rad/s]; ignored when ``heading`` is set.
        heading: absolute yaw target in the world [rad], or None to integrate ``yaw_rate``.
        height: base height above the ground [m].
        pitch: base pitch, positive nose down (rotation about +y) [rad] (eq. 14).
        turn_scale: the yaw rate's cap (tracking ``heading``) or ``yaw_rate`` times this
            (``1``: as given; the mission slows the turn while the wrist cannot keep up).
    """

    gait: GaitMode = GaitMode.STAND
    v_forward: float = 0.0
    v_lateral: float = 0.0
    yaw_rate: float = 0.0
    heading: float | None = None
    height: float = 0.5
    pitch: float = 0.0
    turn_scale: float = 1.0


@dataclass(frozen=True)
class ArmReference:
    """Arm command: wrist point for the Shelbow (eq. 6) and a wrist-joint law (eqs. 7, 8).

    Attributes:
        p_wr_h: desired wrist point WR in the Horizontal Frame [m], (3,).
        v_wr_h: desired WR velocity in the Horizontal Frame [m/s], (3,).
        wrist_mode: law for J5-J7.
        p_ee_h: desired end-effector position in the Horizontal Frame [m] (CARTESIAN, REACH).
        v_ee_h: desired end-effector velocity in the Horizontal Frame [m/s].
        q_wr_d: desired wrist joint angles [rad] (HOLD, IBVS), (3,).
        qd_wr_d: desired wrist joint rates [rad/s], (3,).
        f_ee_h: feed-forward force at the end-effector in the Horizontal Frame [N] (3,), on
            all seven joints as ``J_eeᵀ f`` on top of eqs. 6 and 8: e.g. the weight of a
            carried object. Fed forward at WR alone (``J_wrᵀ f`` on the Shelbow), its moment
            about WR (~0.28 m of wrist) was left to the Shelbow's null space and the soft WR
            spring: the hand sank 0.3 m when a person let go of a 0.52 kg bottle.
        look_w: the world point the camera looks at in LOOK mode [m] (3,).

    In IBVS and LOOK mode the wrist joint references are the visual-servo layer's (integrated
    from the camera's detections, or from the look-at law); ``q_wr_d`` is then not read.
    """

    p_wr_h: FloatArray = field(default_factory=lambda: _vec3(0.55, 0.0, 0.75))
    v_wr_h: FloatArray = field(default_factory=_vec3)
    wrist_mode: WristMode = WristMode.HOLD
    p_ee_h: FloatArray = field(default_factory=lambda: _vec3(0.75, 0.0, 0.7))
    v_ee_h: FloatArray = field(default_factory=_vec3)
    q_wr_d: FloatArray = field(default_factory=_vec3)
    qd_wr_d: FloatArray = field(default_factory=_vec3)
    f_ee_h: FloatArray = field(default_factory=_vec3)
    look_w: FloatArray = field(default_factory=_vec3)


@dataclass(frozen=True)
class GripperReference:
    """Gripper command.

    Attributes:
        opening: desired distance between the pads [m] (0 closes on whatever is between them).
    """

    opening: float = 0.085


@dataclass
class References:
    """The three reference parts; each attribute is replaced whole by its writer."""

    base: BaseReference = field(default_factory=BaseReference)
    arm: ArmReference = field(default_factory=ArmReference)
    gripper: GripperReference = field(default_factory=GripperReference)
