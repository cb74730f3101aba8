"""Arm controller: the decoupled Shelbow + wrist laws (the paper) or the coupled baseline.

* ``DECOUPLED`` (paper Sec. II-D): J1-J4 from :class:`ShelbowController` (eq. 6), J5-J7 from
  :class:`WristController` (eqs. 7, 8).
* ``COUPLED`` (the conventional approach, the ablation's baseline): stiff joint impedance
  ``τ = K_p (q_d − q) + K_d (q̇_d − q̇) + h`` on all seven joints, tracking the 7-joint target
  that the visual-servo layer integrates from IBVS on all 7 joints. Without one (before the
  servo runs, or outside the servoed modes) it holds the last target, at first the
  configuration measured at the first tick.

Torques are clipped to 39 N m (J1-J4) and 9 N m (J5-J7) (``ArmParams``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from sag_app.control.arm_params import ArmMode, ArmParams
from sag_app.control.fastmath import clip_into
from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.control.inputs import ControlInput
from sag_app.control.references import ArmReference, WristMode
from sag_app.control.shelbow import ShelbowController
from sag_app.control.visual_servo import JointTarget
from sag_app.control.wrist import WristController
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel

__all__ = ["ArmController", "home_arm_reference"]

FloatArray = NDArray[np.float64]


def home_arm_reference(robot: RobotModel) -> ArmReference:
    """The arm reference that holds the home pose (``ArmReference()``'s defaults do not).

    WR and EE where they are at home (in H), wrist joints at home, HOLD mode.
    """
    dyn = RobotDynamics(robot)  # at the home pose at rest
    hf = HorizontalFrame(robot.pin.nv)
    hf.update(dyn)
    ix = robot.index
    return ArmReference(
        p_wr_h=hf.position(ix.frame_wr).copy(),
        p_ee_h=hf.position(ix.frame_ee).copy(),
        q_wr_d=np.array(robot.q_home[ix.wrist_q]),
    )


class ArmController:
    """J1-J7 torques [N m] (7,) for the arm reference, clipped to the torque limits.

    Args:
        robot: the loaded robot.
        params: arm gains and mode.

    Attributes:
        shelbow, wrist: the two layers (their last-call attributes feed logging).
        tau: the last torques (7,), after clipping.
    """

    def __init__(self, robot: RobotModel, params: ArmParams) -> None:
        ix = robot.index
        self.params = params
        self.shelbow = ShelbowController(robot, params.shelbow)
        self.wrist = WristController(robot, params.wrist)
        self._q_hold = np.zeros(7)  # coupled: the last 7-joint target
        self._qd_hold = np.zeros(7)
        self._hold_valid = False
        self._x_h, self._xd_h = np.zeros(3), np.zeros(3)  # coupled: WR in H and its rate
        self.tau = np.zeros(7)
        self._split_of: FloatArray | None = None
        self._split = (self.tau[:4], self.tau[4:])
        self._q = np.asarray(ix.arm_q)
        self._v = np.asarray(ix.arm_v)
        self._frame_ee = ix.frame_ee
        self._v_block = np.ix_(self._v, self._v)
        self._limit = np.array([params.shelbow.tau_max] * 4 + [params.wrist.tau_max] * 3)
        self._neg_limit = -self._limit
        c = params.coupled
        self._kp_c = np.array([c.kp_shelbow] * 4 + [c.kp_wrist] * 3)
        self._kd_c = np.array([c.kd_shelbow] * 4 + [c.kd_wrist] * 3)
        self._sh_q = np.asarray(ix.shelbow_q, dtype=np.intp).ravel()
        self._posture = np.zeros(4)  # the posture held after a reach [rad]
        self._posture_gap = np.zeros(4)  # its way back home [rad] (a buffer)
        self._posture_held = False
        self._posture_t = 0.0

    @property
    def mode(self) -> ArmMode:
        """Decoupled (paper) or coupled (baseline)."""
        return self.params.mode

    def compute(
        self,
        inp: ControlInput,
        ref: ArmReference,
        servo: JointTarget | None = None,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """Arm torques (7,) [N m].

        Args:
            inp: this tick's state, dynamics and Horizontal Frame.
            ref: the arm reference.
            servo: the visual-servo layer's joint target (wrist joints, or all 7 when coupled)
                in the servoed wrist modes (IBVS, LOOK), else None.
            out: optional (7,) output (defaults to :attr:`tau`).
        """
        tau = self.tau if out is None else out
        q, v, dyn, hf = inp.q, inp.v, inp.dyn, inp.hf
        if self.params.mode is ArmMode.COUPLED:
            self._coupled(q, v, dyn, servo, tau)
            self._measure_wr(v, hf)
        else:
            if tau is not self._split_of:  # views on the Shelbow and wrist parts, made once
                self._split_of, self._split = tau, (tau[:4], tau[4:])
            tau_sh, tau_wr = self._split
            self.wrist.compute(inp, ref, servo, tau_wr)  # first: REACH plans its motion
            reach = self.wrist.reach
            if reach is None:
                held = self._held_posture(inp.t, ref.wrist_mode)
                self.shelbow.compute(inp, ref, tau_sh, held_posture=held)
            else:  # the Shelbow follows the reach too: WR point and null-space posture
                wr_ref = replace(ref, p_wr_h=reach.p_wr_h, v_wr_h=reach.v_wr_h)
                self.shelbow.compute(inp, wr_ref, tau_sh, reach.q_d[:4], reach.qd_d[:4])
                tau += dyn.M[self._v_block] @ reach.qdd_d  # inertial feed-forward of the path
                if self.params.shelbow.posture_return_rate is not None:
                    np.take(q, self._sh_q, out=self._posture)  # where the reach leaves it
                    self._posture_held, self._posture_t = True, inp.t
        if any(ref.f_ee_h.tolist()):  # (ndarray.any's Python wrapper costs 7 times this)
            self._add_payload(ref, hf, tau)
        clip_into(tau, self._neg_limit, self._limit)
        if out is not None:
            np.copyto(self.tau, tau)
        return tau

    def _held_posture(self, t: float, mode: WristMode) -> FloatArray | None:
        """The Shelbow's posture after a reach [rad] (4,): held while the wrist holds,
        walked back to the configured one at ``posture_return_rate`` otherwise; None once
        it is there (or with no reach before)."""
        if not self._posture_held:
            return None
        dt, self._posture_t = t - self._posture_t, t
        if mode is not WristMode.HOLD:
            rate = self.params.shelbow.posture_return_rate
            assert rate is not None
            step = rate * dt
            gap = np.subtract(self.shelbow.q0, self._posture, out=self._posture_gap)
            if max(gap.max(), -gap.min()) <= step:
                self._posture_held = False
                return None
            self._posture += np.clip(gap, -step, step, out=gap)
        return self._posture

    def _add_payload(self, ref: ArmReference, hf: HorizontalFrame, tau: FloatArray) -> None:
        """``tau += J_eeᵀ f_ee_h`` on the arm's joints: a carried object's weight held at the
        end-effector, where it hangs (called only when ``f_ee_h`` is not zero)."""
        J = hf.linear_jacobian(self._frame_ee)[:, self._v]
        tau += ref.f_ee_h @ J

    @property
    def p_wr_h(self) -> FloatArray:
        """WR in the Horizontal Frame at the last tick [m] (3,), in both modes."""
        return self._x_h if self.params.mode is ArmMode.COUPLED else self.shelbow.x_h

    @property
    def v_wr_h(self) -> FloatArray:
        """WR rate in the Horizontal Frame at the last tick [m/s] (3,), in both modes."""
        return self._xd_h if self.params.mode is ArmMode.COUPLED else self.shelbow.xd_h

    def _measure_wr(self, v: FloatArray, hf: HorizontalFrame) -> None:
        """Coupled mode: WR in H and its rate (the Shelbow law, which measures them, is off)."""
        frame = self.shelbow.frame
        np.copyto(self._x_h, hf.position(frame))
        np.matmul(hf.linear_jacobian(frame), v, out=self._xd_h)

    def _coupled(
        self,
        q: FloatArray,
        v: FloatArray,
        dyn: RobotDynamics,
        servo: JointTarget | None,
        out: FloatArray,
    ) -> None:
        """Stiff joint impedance on all 7 joints + h (the conventional baseline)."""
        if servo is not None:
            np.copyto(self._q_hold, servo.q_d)
            np.copyto(self._qd_hold, servo.qd_d)
        elif not self._hold_valid:
            np.copyto(self._q_hold, q[self._q])
        else:
            self._qd_hold.fill(0.0)
        self._hold_valid = True
        q_err, qd_err = self._q_hold - q[self._q], self._qd_hold - v[self._v]
        out[:] = self._kp_c * q_err + self._kd_c * qd_err
        out += dyn.h[self._v]
