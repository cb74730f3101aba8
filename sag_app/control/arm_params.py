"""Gains and limits of the arm layers and the visual-servo loop (one ``[arm]`` scenario table).

Defaults are the paper's where it gives them (Sec. IV, IV-A): Shelbow Cartesian impedance
K_p = 50 N/m, K_d = 5 N s/m along y and z of the Horizontal Frame; wrist joint impedance
K_p = 100 N m/rad, K_d = 5 N m s/rad; IBVS gain λ = 3. The others are our choices, justified
next to each field. Four IBVS defaults are not the paper's: the exact feature-Jacobian wrist
law, the camera-motion and target-motion feed-forwards, and the rate bound in feature space
(the robot's best configuration; the paper's eqs. 12-13 without the feed-forwards, each joint's
rate clipped on its own, are the ``paper`` profile, :mod:`sag_app.profiles`). Overridable from
the CLI, e.g. ``--set arm.mode=coupled`` or
``--set arm.shelbow.kp=[100.0, 50.0, 50.0]``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from sag_app.config import param
from sag_app.errors import ConfigError

Vec3 = tuple[float, float, float]


class ArmMode(enum.Enum):
    """Which arm architecture runs (the coupled one is the ablation's baseline)."""

    DECOUPLED = "decoupled"  # the paper: soft Shelbow impedance (eq. 6) + IBVS on the wrist only
    COUPLED = "coupled"  # conventional: IBVS on all 7 joints, stiff joint position/velocity


class IbvsLaw(enum.Enum):
    """How the feature error becomes wrist joint rates."""

    PAPER = "paper"  # eqs. 12-13 as written: xi = -λ L⁺ e, q̇ = J_wr⁺ R xi
    FEATURE_JACOBIAN = "feature_jacobian"  # q̇ = -λ (L R^T J_wr)⁺ e: exact de/dt = -λ e


class RateBound(enum.Enum):
    """How a wrist rate command beyond the joints' rated speed is brought within it."""

    CLIP = "clip"  # each joint's rate clipped to its bound on its own
    FEATURES = "features"  # the bounded rates whose feature motion is nearest the command's


@dataclass(frozen=True)
class ShelbowParams:
    """Cartesian impedance of the wrist point WR in the Horizontal Frame (eq. 6), J1-J4.

    ``kp[0]``/``kd[0]`` (x, forward) are not in the paper: 100 N/m with 7 N s/m keeps the same
    damping ratio as y, z (K_d ∝ √K_p) and is only twice as stiff, so a push along the arm is
    also absorbed softly, while the forward reach, which carries no vision task, drifts less.
    J_sh is 3x4, so one Shelbow DoF (the elbow swivel about the shoulder-wrist line) is not
    held by the impedance: a weak joint posture spring, projected into the null space of J_sh,
    keeps it near ``q_posture`` without changing the Cartesian stiffness at WR. During the
    open-loop REACH (vision off) the elbow must follow the planned swivel, or the wrist joints
    point the gripper elsewhere: the null-space gains are then ``*_null_reach`` (still
    invisible at WR).

    Near the shoulder's singularity (J2 = 0, where the Search's circle and the Approach's
    wrist points lie) J1 and J3 are coaxial and the swivel is them turning against each other:
    there the posture spring's damping rises linearly from ``kd_null`` at ``|J2| =
    singular_band`` to ``kd_null_singular`` at J2 = 0, so there the spring swivels the elbow
    back slower than the wrist can turn the camera (with WR held, within 0.3 rad of J2 = 0:
    0.98 rad/s, and 2.04 at ``kd_null`` alone; the wrist's rated speed is 1.22 rad/s).
    Elsewhere, as in the pushes of IV-A, it is damped as before.

    When the reach ends, the elbow may be far from ``q_posture``. Stepped back to it after a
    crouched reach for a mug on a low table, the weak spring swivelled the arm: J3 turned from
    1.93 to 3.48 rad, the wrist point rose 0.37 m and fell 0.51 m within 1.5 s, and a finger
    struck the table. So the spring holds the posture the reach left while the wrist holds
    (the miss's recovery, the carry) and walks it back at ``posture_return_rate`` once the
    camera servos again (:class:`~sag_app.control.arm.ArmController`).
    """

    kp: Vec3 = param((100.0, 50.0, 50.0), lo=0.0, hi=5000.0, doc="stiffness x, y, z [N/m]")
    kd: Vec3 = param((7.0, 5.0, 5.0), lo=0.0, hi=500.0, doc="damping x, y, z [N s/m]")
    kp_null: float = param(5.0, lo=0.0, hi=200.0, doc="null-space posture stiffness [N m/rad]")
    kd_null: float = param(1.0, lo=0.0, hi=50.0, doc="null-space posture damping [N m s/rad]")
    kd_null_singular: float = param(
        8.0, lo=0.0, hi=50.0, doc="null-space damping at the shoulder's singularity J2 = 0"
    )
    singular_band: float = param(
        0.5, lo=0.01, hi=3.0, doc="|J2| below which the damping rises towards it [rad]"
    )
    kp_null_reach: float = param(40.0, lo=0.0, hi=500.0, doc="null-space gain in REACH [N m/rad]")
    kd_null_reach: float = param(6.0, lo=0.0, hi=50.0, doc="null-space damping in REACH")
    q_posture: tuple[float, float, float, float] | None = param(
        None, lo=-6.3, hi=6.3, doc="J1-J4 posture [rad]; none = the home pose"
    )
    posture_return_rate: float | None = param(
        0.3,
        lo=0.01,
        hi=10.0,
        doc="after an open-loop reach the posture spring holds J1-J4 where the reach left "
        "them while the wrist holds (HOLD) and returns them to q_posture at this rate once "
        "it does not [rad/s]; none = back to q_posture at once",
    )
    tau_max: float = param(39.0, lo=0.0, hi=39.0, doc="torque limit J1-J4 [N m] (Gen3 large)")


@dataclass(frozen=True)
class WristParams:
    """Wrist J5-J7: joint impedance (eq. 8) and end-effector Cartesian impedance (eq. 7).

    The Cartesian gains (eq. 7, search only) are not in the paper: 200 N/m and 10 N s/m give a
    ≈ 0.1 m EE error a force of ≈ 20 N, i.e. ≈ 5 N m on a ≈ 0.25 m wrist lever, inside the
    9 N m limit. J7 does not move the EE point (it lies on the J7 axis), so in CARTESIAN mode the
    joint spring ``kp_null`` towards ``q_wr_d`` acts in the null space of the 3x3 J_wr.
    """

    kp: float = param(100.0, lo=0.0, hi=1000.0, doc="joint stiffness (eq. 8) [N m/rad]")
    kd: float = param(5.0, lo=0.0, hi=100.0, doc="joint damping (eq. 8) [N m s/rad]")
    kp_cart: float = param(200.0, lo=0.0, hi=5000.0, doc="EE stiffness (eq. 7) [N/m]")
    kd_cart: float = param(10.0, lo=0.0, hi=500.0, doc="EE damping (eq. 7) [N s/m]")
    kp_null: float = param(5.0, lo=0.0, hi=100.0, doc="null-space posture [N m/rad]")
    kd_null: float = param(0.5, lo=0.0, hi=20.0, doc="null-space damping [N m s/rad]")
    reach_time_s: float = param(1.5, lo=0.0, hi=10.0, doc="REACH duration [s] (0: a step)")
    tau_max: float = param(9.0, lo=0.0, hi=9.0, doc="torque limit J5-J7 [N m] (Gen3 small)")


@dataclass(frozen=True)
class CoupledParams:
    """The conventional baseline: stiff joint position/velocity control of all 7 joints.

    Stiff means the joint error under the ≈ 10-20 N pushes of the disturbance experiment stays
    at a few hundredths of a radian: 400 N m/rad on J1-J4 (gravity is compensated by h).
    """

    kp_shelbow: float = param(400.0, lo=0.0, hi=5000.0, doc="[N m/rad]")
    kd_shelbow: float = param(30.0, lo=0.0, hi=500.0, doc="[N m s/rad]")
    kp_wrist: float = param(100.0, lo=0.0, hi=1000.0, doc="[N m/rad]")
    kd_wrist: float = param(5.0, lo=0.0, hi=100.0, doc="[N m s/rad]")
    max_rate: float = param(0.87, lo=0.01, hi=5.0, doc="bound on the 7 joint rates [rad/s]")


@dataclass(frozen=True)
class IbvsParams:
    """The 30 Hz visual-servo loop (eqs. 9-13)."""

    lam: float = param(3.0, lo=0.0, hi=50.0, doc="IBVS gain λ [1/s] (paper: 3.0)")
    law: IbvsLaw = param(
        IbvsLaw.FEATURE_JACOBIAN,
        doc="feature_jacobian (default), or paper (eqs. 12-13: the wrist lags the Shelbow while "
        "the wrist point is lowered for the grasp, and a bottle 0.4 m away leaves the image)",
    )
    damping: float = param(0.0, lo=0.0, hi=1.0, doc="damped pseudo-inverse μ [-]")
    max_rate: float = param(1.2218, lo=0.01, hi=5.0, doc="bound on wrist rates [rad/s]")
    rate_bound: RateBound = param(
        RateBound.FEATURES,
        doc="features (default): a command beyond max_rate becomes the bounded wrist rates whose "
        "image motion is nearest the command's, the point feature nearer its edge first, the "
        "roll row yielding while its error is small; clip: each joint clipped on its own (the "
        "paper profile)",
    )
    roll_weight: float = param(
        0.1, lo=0.01, hi=1.0, doc="the roll row's weight against the point rows' in rate_bound"
    )
    rate_bound_damping: float = param(
        0.3,
        lo=0.0,
        hi=10.0,
        doc="rate_bound's pull towards the joint-by-joint clip (damps it near the wrist's "
        "singularity, J6 = 0)",
    )
    limit_margin: float = param(0.05, lo=0.0, hi=0.5, doc="distance kept from J6 limits [rad]")
    hold_rate_between_frames: bool = param(
        True, doc="integrate the last rate at 1 kHz between frames (false: hold q_wr_d)"
    )
    compensate_camera_motion: bool = param(
        True, doc="cancel the measured feature motion caused by the Shelbow and base"
    )
    edge_gain: float = param(
        1.0,
        lo=1.0,
        hi=10.0,
        doc="the point features' gain rises from λ, past half-way to the image's edge, to this "
        "multiple of λ at the edge; 1 = λ throughout (the paper)",
    )
    target_motion: bool = param(
        True,
        doc="feed forward the target's own image motion, estimated from consecutive frames "
        "less what the camera's motion explains (needs compensate_camera_motion, and the rate "
        "held between frames: with the reference held, a still target is followed at half λ)",
    )


@dataclass(frozen=True)
class ArmParams:
    """All arm gains: ``[arm]`` and its ``shelbow``, ``wrist``, ``coupled``, ``ibvs`` tables."""

    mode: ArmMode = param(ArmMode.DECOUPLED)
    shelbow: ShelbowParams = param(ShelbowParams())
    wrist: WristParams = param(WristParams())
    coupled: CoupledParams = param(CoupledParams())
    ibvs: IbvsParams = param(IbvsParams())

    def __post_init__(self) -> None:
        if self.shelbow.q_posture is not None and len(self.shelbow.q_posture) != 4:
            raise ConfigError("arm.shelbow.q_posture needs 4 values (J1-J4)")
