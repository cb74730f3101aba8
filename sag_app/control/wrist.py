"""Wrist (J5-J7): joint impedance (eq. 8), EE Cartesian impedance (eq. 7), open-loop reach.

::

    HOLD:       τ_wr = K_pj (q_d − q_wr) + K_dj (q̇_d − q̇_wr) + h_wr                  (eq. 8)
    IBVS, LOOK: eq. 8 on the visual-servo layer's targets (eq. 13, or the look-at law)
    CARTESIAN:  τ_wr = J_wrᵀ [K_pc (x_e^d − x_e) + K_dc (ẋ_e^d − ẋ_e)] + h_wr + N τ_0  (eq. 7)
    REACH:      eq. 8 along a smooth path to joint targets solved once (:class:`ReachMotion`)

``J_wr`` (3, 3): translational rows of the H-frame EE Jacobian, wrist columns. The EE point lies
on the J7 axis, so J_wr has rank 2; ``N τ_0`` (a weak spring to ``q_wr_d``, projected onto the
directions J_wr cannot see) holds J7 and keeps the law well posed. ``h_wr``: J5-J7 rows of the
floating-base ``nle`` (see :mod:`sag_app.control.shelbow` for what it does and does not hold).
"""

from __future__ import annotations

import logging

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.control.arm_params import WristParams
from sag_app.control.fastmath import as_slice
from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.control.inputs import ControlInput
from sag_app.control.references import ArmReference, WristMode
from sag_app.control.visual_servo import JointTarget
from sag_app.errors import ModelError
from sag_app.robot.model import RobotModel

__all__ = ["ReachMotion", "WristController", "solve_reach"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ReachMotion:
    """The open-loop REACH: solved once, then followed on a smooth joint path.

    ``q_d = q_0 + s(τ) (q_goal − q_0)``, ``s(τ) = (1 − cos πτ) / 2``, ``τ = t / T``: zero
    velocity at both ends, so neither a wrist step nor its reaction on the soft Shelbow excites
    the arm. The wrist tracks ``q_d`` with eq. 8; the Shelbow tracks the WR point of the path,
    ``p_wr_h = FK(q_d)`` and ``v_wr_h = J_wr q̇_d`` (filled in by the wrist controller), with
    ``q_d[:4]`` as its null-space posture, so its Cartesian and posture targets agree; the arm
    controller adds the inertial feed-forward ``M_a q̈_d``. Advanced once per control tick.

    Args:
        q_start: arm joints at entry (7,) [rad]; q_goal: the solution (7,) [rad].
        duration: T [s] (0: jump to the goal); dt: control period [s].
        goal_h: the wrist point and end-effector it was solved for, in H [m] (6,) (None:
            unknown; then :meth:`aims_at` is never true).

    Attributes:
        q_d, qd_d, qdd_d: the joint path (7,) [rad, rad/s, rad/s²]; p_wr_h, v_wr_h: its WR (3,).
        goal_h: the wrist point and end-effector goals it was solved for, in H [m] (6,).
    """

    def __init__(
        self,
        q_start: FloatArray,
        q_goal: FloatArray,
        duration: float,
        dt: float,
        goal_h: FloatArray | None = None,
    ) -> None:
        self.q_goal = q_goal
        self._q0, self._dq = q_start.copy(), q_goal - q_start
        self._duration, self._dt, self._t = duration, dt, 0.0
        self.q_d, self.qd_d, self.qdd_d = q_start.copy(), np.zeros(7), np.zeros(7)
        self.p_wr_h, self.v_wr_h = np.zeros(3), np.zeros(3)
        self.goal_h = np.full(6, np.nan) if goal_h is None else goal_h

    def aims_at(self, p_wr_h: FloatArray, p_ee_h: FloatArray) -> bool:
        """Was this motion solved for these goals (a staged reach writes a new one)?"""
        g = self.goal_h
        return bool(
            g[0] == p_wr_h[0] and g[1] == p_wr_h[1] and g[2] == p_wr_h[2]
            and g[3] == p_ee_h[0] and g[4] == p_ee_h[1] and g[5] == p_ee_h[2]
        )  # fmt: skip

    def advance(self) -> None:
        """One tick along the profile."""
        self._t += self._dt
        tau = 1.0 if self._duration <= 0.0 else min(1.0, self._t / self._duration)
        s = 0.5 - 0.5 * np.cos(np.pi * tau)
        moving = 0.0 < tau < 1.0
        w = np.pi / self._duration if moving else 0.0
        sd, sdd = 0.5 * w * np.sin(np.pi * tau), 0.5 * w * w * np.cos(np.pi * tau)
        self.q_d[:] = self._q0 + s * self._dq
        self.qd_d[:] = sd * self._dq
        self.qdd_d[:] = sdd * self._dq


class WristController:
    """Torques of J5-J7 for the wrist mode of the reference (unclipped).

    Args:
        robot: the loaded robot.
        params: gains.

    Attributes:
        reach: the current :class:`ReachMotion`, or None outside REACH. The arm controller
            also drives the Shelbow along it (WR point and null-space posture).
    """

    def __init__(self, robot: RobotModel, params: WristParams) -> None:
        ix = robot.index
        self.robot = robot
        self.params = params
        self._v = as_slice(ix.wrist_v)  # contiguous: views on q, v and h
        self._q = as_slice(ix.wrist_q)
        self._tmp = np.zeros(3)
        self._q0 = int(np.asarray(ix.wrist_q).ravel()[0])  # the wrist's first q and v entries
        self._v0 = int(np.asarray(ix.wrist_v).ravel()[0])
        if not (isinstance(self._q, slice) and isinstance(self._v, slice)):
            raise ModelError(f"wrist joints q {ix.wrist_q}, v {ix.wrist_v} are not contiguous")
        self._kp_kd = (float(params.kp), float(params.kd))
        self._arm_q = np.asarray(ix.arm_q)
        self._arm_v = np.asarray(ix.arm_v)
        self._q_path = robot.q_home.copy()
        self._frame_ee, self._frame_wr = ix.frame_ee, ix.frame_wr
        self._dt = float(robot.mj.opt.timestep)
        self.reach: ReachMotion | None = None
        self._reach_data = robot.pin.createData()

    def compute(
        self,
        inp: ControlInput,
        ref: ArmReference,
        servo: JointTarget | None,
        out: FloatArray,
    ) -> FloatArray:
        """Write τ_wr (3,) [N m] into ``out``.

        Args:
            inp: this tick's state, dynamics and Horizontal Frame.
            ref: the arm reference (its wrist mode selects the law).
            servo: the visual-servo layer's wrist target in IBVS / LOOK mode (without one,
                those modes hold ``ref.q_wr_d``).
            out: (3,) output.
        """
        q, v, dyn, hf = inp.q, inp.v, inp.dyn, inp.hf
        mode = ref.wrist_mode
        if mode is not WristMode.REACH:
            self.reach = None
        if mode is WristMode.CARTESIAN:
            self._cartesian(q, v, hf, ref, out)
        elif mode is WristMode.REACH:
            if self.reach is None or not self.reach.aims_at(ref.p_wr_h, ref.p_ee_h):
                self.reach = self._plan_reach(q, hf, ref)  # a new goal: a new path from here
            self.reach.advance()
            self._reach_wr_point(q, hf, self.reach)
            self._joint(q, v, self.reach.q_d[4:], self.reach.qd_d[4:], out)
        elif servo is not None:  # IBVS, LOOK
            self._joint_h(q, v, dyn.h, servo.q_d, servo.qd_d, out)
            return out
        else:  # HOLD
            self._joint_h(q, v, dyn.h, ref.q_wr_d, ref.qd_wr_d, out)
            return out
        out += dyn.h[self._v]
        return out

    def _plan_reach(self, q: FloatArray, hf: HorizontalFrame, ref: ArmReference) -> ReachMotion:
        q_goal = solve_reach(self.robot, q, hf, ref, self._reach_data)
        self._q_path = q.copy()
        goal_h = np.concatenate((ref.p_wr_h, ref.p_ee_h))
        return ReachMotion(q[self._arm_q], q_goal, self.params.reach_time_s, self._dt, goal_h)

    def _reach_wr_point(self, q: FloatArray, hf: HorizontalFrame, reach: ReachMotion) -> None:
        """WR of the joint path in H (current base pose): position and rate."""
        model, data = self.robot.pin, self._reach_data
        np.copyto(self._q_path, q)
        self._q_path[self._arm_q] = reach.q_d
        J = pin.computeFrameJacobian(model, data, self._q_path, self._frame_wr, _LWA)
        p_w = pin.updateFramePlacement(model, data, self._frame_wr).translation
        reach.p_wr_h[:] = hf.rotate_in(p_w - hf.p_wb)
        reach.v_wr_h[:] = hf.rotate_in(J[:3, self._arm_v] @ reach.qd_d)

    def _joint_h(
        self,
        q: FloatArray,
        v: FloatArray,
        h: FloatArray,
        q_d: FloatArray,
        qd_d: FloatArray,
        out: FloatArray,
    ) -> None:
        """Eq. 8 with h (compiled: three joints)."""
        kp, kd = self._kp_kd
        _eq8_at_kernel(q_d, qd_d, q, v, h, self._q0, self._v0, kp, kd, out)

    def _joint(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, qd_d: FloatArray, out: FloatArray
    ) -> None:
        """Eq. 8 without h."""
        p, tmp = self.params, self._tmp
        np.subtract(q_d, q[self._q], out=out)
        out *= p.kp
        np.subtract(qd_d, v[self._v], out=tmp)
        tmp *= p.kd
        out += tmp

    def _cartesian(
        self, q: FloatArray, v: FloatArray, hf: HorizontalFrame, ref: ArmReference, out: FloatArray
    ) -> None:
        """Eq. 7 without h, plus the null-space posture spring."""
        p = self.params
        J_h = hf.jacobian(self._frame_ee)
        J_wr = J_h[:3, self._v]
        x_e = hf.position(self._frame_ee)
        xd_e = J_h[:3] @ v
        force = p.kp_cart * (ref.p_ee_h - x_e) + p.kd_cart * (ref.v_ee_h - xd_e)
        tau0 = p.kp_null * (ref.q_wr_d - q[self._q]) - p.kd_null * v[self._v]
        projector = np.eye(3) - np.linalg.pinv(J_wr, rcond=1e-3) @ J_wr
        out[:] = J_wr.T @ force + projector @ tau0


def solve_reach(
    robot: RobotModel,
    q: FloatArray,
    hf: HorizontalFrame,
    ref: ArmReference,
    data: pin.Data,
    iterations: int = 60,
    damping: float = 1e-3,
) -> FloatArray:
    """Arm joint targets (7,) [rad] for a grasp pose, by damped least squares (run once).

    Seven equations for seven joints, with the base frozen at its current pose: WR at
    ``ref.p_wr_h``, EE at ``ref.p_ee_h`` (both in H) and the finger axis (the gripper y axis)
    horizontal, so the fingers close in a horizontal plane around an upright bottle. The pose is
    reachable only if ``|p_ee_h − p_wr_h|`` equals the wrist length (J6's axis passes through WR
    and the EE lies on J7's axis, ≈ 0.29 m here); otherwise the result is the least-squares
    compromise and a warning is logged.

    Args:
        robot: the loaded robot.
        q: current configuration (nq,), the initial guess.
        hf: Horizontal Frame of the current tick.
        ref: the arm reference (``p_wr_h``, ``p_ee_h``).
        data: a pinocchio Data of ``robot.pin`` to work in.
        iterations: DLS iterations; damping: μ² of the DLS.
    """
    ix = robot.index
    arm_q, arm_v = np.asarray(ix.arm_q), np.asarray(ix.arm_v)
    target_wr, target_ee = hf.to_world(ref.p_wr_h), hf.to_world(ref.p_ee_h)
    qi = q.copy()
    err, jac = np.zeros(7), np.zeros((7, 7))
    for _ in range(iterations):
        pin.framesForwardKinematics(robot.pin, data, qi)
        pin.computeJointJacobians(robot.pin, data, qi)
        J_wr = pin.getFrameJacobian(robot.pin, data, ix.frame_wr, _LWA)[:, arm_v]
        J_ee = pin.getFrameJacobian(robot.pin, data, ix.frame_ee, _LWA)[:, arm_v]
        y_axis = data.oMf[ix.frame_ee].rotation[:, 1]
        err[0:3] = target_wr - data.oMf[ix.frame_wr].translation
        err[3:6] = target_ee - data.oMf[ix.frame_ee].translation
        err[6] = -y_axis[2]
        jac[0:3], jac[3:6] = J_wr[:3], J_ee[:3]
        jac[6] = y_axis[1] * J_ee[3] - y_axis[0] * J_ee[4]  # d(y_z)/dt = (ω × y)_z
        if float(err @ err) < 1e-10:
            break
        qi[arm_q] += jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(7), err)
    if float(err @ err) > 1e-6:
        log.warning("reach pose not met: residual %.3g m", float(np.sqrt(err @ err)))
    lo, hi = robot.pin.lowerPositionLimit[arm_q], robot.pin.upperPositionLimit[arm_q]
    out: FloatArray = np.clip(qi[arm_q], lo, hi)
    return out


@kernel
def _eq8_kernel(
    q_d: FloatArray, q: FloatArray, qd_d: FloatArray, v: FloatArray, h: FloatArray,
    kp: float, kd: float, out: FloatArray,
) -> None:  # fmt: skip
    """Eq. 8 with h, ``k_p (q_d − q) + k_d (q̇_d − q̇) + h``, elementwise into ``out``
    (compiled, numba)."""
    for k in range(out.shape[0]):
        out[k] = (q_d[k] - q[k]) * kp + (qd_d[k] - v[k]) * kd + h[k]


@kernel
def _eq8_at_kernel(
    q_d: FloatArray, qd_d: FloatArray, q: FloatArray, v: FloatArray, h: FloatArray, q0: int,
    v0: int, kp: float, kd: float, out: FloatArray,
) -> None:  # fmt: skip
    """:func:`_eq8_kernel` on the wrist's entries of the whole ``q``, ``v`` and ``h`` (from
    ``q0`` and ``v0`` on; compiled, numba): no views to make per call."""
    for k in range(out.shape[0]):
        out[k] = (q_d[k] - q[q0 + k]) * kp + (qd_d[k] - v[v0 + k]) * kd + h[v0 + k]
