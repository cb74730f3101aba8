"""Shelbow (J1-J4): Cartesian impedance of the wrist point WR in the Horizontal Frame (eq. 6).

::

    τ_sh = J_shᵀ [K_p (x_d − x) + K_d (ẋ_d − ẋ)] + h_sh + N τ_posture          (eq. 6)
    N = I − J_shᵀ (J_sh J_shᵀ)⁻¹ J_sh,   τ_posture = k_q (q_0 − q_sh) − d_q q̇_sh

* ``x``, ``ẋ``: WR in H and its rate, ``J_h v`` with the *full* v (base motion included), so
  the spring connects WR to a point that moves with the base's horizontal pose;
* ``J_sh`` (3, 4): translational rows of the H-frame WR Jacobian, Shelbow columns (the base
  columns are not actuated);
* ``h_sh``: the J1-J4 rows of the floating-base ``nle = C(q, v) v + g(q)``. They hold the arm's
  gravity and every velocity-product term, including the centrifugal and Coriolis torques that
  base rotation induces on the arm, all computable from the measured state. What eq. 1 adds on
  a floating base, ``M_ab q̈_b``, needs the base acceleration, which is not measured: it acts
  as an inertial disturbance that the soft spring absorbs (the paper's "effects of the legs are
  indirectly transmitted to the camera through the arm").
* ``N``: the static null-space projector of ``J_shᵀ``: ``(J_sh⁺)ᵀ N = 0``, so at equilibrium
  the posture term adds no force at WR and the stiffness seen by a push stays ``K_p``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sag_app.control.arm_params import ShelbowParams
from sag_app.control.fastmath import as_slice, solve3_sym
from sag_app.control.inputs import ControlInput
from sag_app.control.references import ArmReference
from sag_app.robot.model import RobotModel

__all__ = ["ShelbowController"]

FloatArray = NDArray[np.float64]


class ShelbowController:
    """Torques of J1-J4 from eq. 6 (unclipped; the arm controller clips).

    Args:
        robot: the loaded robot (indices, home pose).
        params: gains.

    Attributes:
        x_h: WR in H at the last call [m] (3,).
        xd_h: WR rate in H at the last call [m/s] (3,).
        force_h: the impedance force at WR in H at the last call [N] (3,).
    """

    def __init__(self, robot: RobotModel, params: ShelbowParams) -> None:
        ix = robot.index
        self.params = params
        self.frame = ix.frame_wr  # pinocchio frame of WR
        self._v = as_slice(ix.shelbow_v)  # contiguous: views on q, v, h and the Jacobian
        self._q = as_slice(ix.shelbow_q)
        posture = params.q_posture
        self._q0 = np.array(robot.q_home[self._q] if posture is None else posture, dtype=float)
        self._q0_f = tuple(self._q0.tolist())
        self._kp = tuple(float(k) for k in params.kp)
        self._kd = tuple(float(k) for k in params.kd)
        self.x_h = np.zeros(3)
        self.xd_h = np.zeros(3)
        self.force_h = np.zeros(3)

    def compute(
        self,
        inp: ControlInput,
        ref: ArmReference,
        out: FloatArray,
        q_posture: FloatArray | None = None,
        qd_posture: FloatArray | None = None,
    ) -> FloatArray:
        """Write τ_sh (4,) [N m] into ``out``.

        Args:
            inp: this tick's state (``q``, ``v``, pinocchio conventions), dynamics and Horizontal
                Frame, all updated.
            ref: the arm reference (``p_wr_h``, ``v_wr_h``).
            out: (4,) output.
            q_posture: a moving null-space posture [rad] (4,) (REACH), tracked with the
                ``*_null_reach`` gains; None = the configured posture and gains.
            qd_posture: its rate [rad/s] (4,) (with ``q_posture``).
        """
        q, v, hf = inp.q, inp.v, inp.hf
        J_h = hf.linear_jacobian(self.frame)
        hf.position_into(self.frame, self.x_h)
        np.matmul(J_h, v, out=self.xd_h)
        # eq. 6 on Python floats (three forces, four joints: a numpy call costs more than the
        # arithmetic): spring-damper at WR in H, mapped through J_shᵀ, plus h_sh
        (kx, ky, kz), (dx, dy, dz) = self._kp, self._kd
        (px, py, pz), (vx, vy, vz) = ref.p_wr_h.tolist(), ref.v_wr_h.tolist()
        (xx, xy, xz), (ux, uy, uz) = self.x_h.tolist(), self.xd_h.tolist()
        fx = kx * (px - xx) + dx * (vx - ux)
        fy = ky * (py - xy) + dy * (vy - uy)
        fz = kz * (pz - xz) + dz * (vz - uz)
        self.force_h[:] = (fx, fy, fz)
        # J_sh (3, 4): the translational rows, Shelbow columns, as rows a, b, c of floats (the
        # four joints written out: a comprehension's call costs more than its arithmetic)
        (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = J_h[:, self._v].tolist()
        h0, h1, h2, h3 = inp.dyn.h[self._v].tolist()
        # J_shᵀ F + h_sh
        t0, t1 = a0 * fx + b0 * fy + c0 * fz + h0, a1 * fx + b1 * fy + c1 * fz + h1
        t2, t3 = a2 * fx + b2 * fy + c2 * fz + h2, a3 * fx + b3 * fy + c3 * fz + h3
        p = self.params
        q0, q1, q2, q3 = q[self._q].tolist()
        v0, v1, v2, v3 = v[self._v].tolist()
        if q_posture is None:  # τ_0 = k_p (q_0 − q) − k_d q̇
            kp, kd = p.kp_null, p.kd_null
            r0, r1, r2, r3 = self._q0_f
            n0, n1 = (r0 - q0) * kp - v0 * kd, (r1 - q1) * kp - v1 * kd
            n2, n3 = (r2 - q2) * kp - v2 * kd, (r3 - q3) * kp - v3 * kd
        else:  # τ_0 = k_p (q_p − q) + k_d (q̇_p − q̇)
            kp, kd = p.kp_null_reach, p.kd_null_reach
            r0, r1, r2, r3 = q_posture.tolist()
            w0, w1, w2, w3 = (0.0,) * 4 if qd_posture is None else qd_posture.tolist()
            n0, n1 = (r0 - q0) * kp + (w0 - v0) * kd, (r1 - q1) * kp + (w1 - v1) * kd
            n2, n3 = (r2 - q2) * kp + (w2 - v2) * kd, (r3 - q3) * kp + (w3 - v3) * kd
        if not (n0 or n1 or n2 or n3):  # no posture torque: nothing to project
            out[:] = (t0, t1, t2, t3)
            return out
        # tau + N τ_0, the posture torque invisible at WR statically:
        # N τ_0 = τ_0 − J_shᵀ (J_sh J_shᵀ + μ² I)⁻¹ J_sh τ_0, the projector applied without
        # forming it; μ² = 1e-8 m² keeps the solve finite at a stretched-arm singularity (no
        # effect elsewhere)
        reg = 1e-8
        y0, y1, y2 = solve3_sym(
            a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3 + reg,
            a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3,
            a0 * c0 + a1 * c1 + a2 * c2 + a3 * c3,
            b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3 + reg,
            b0 * c0 + b1 * c1 + b2 * c2 + b3 * c3,
            c0 * c0 + c1 * c1 + c2 * c2 + c3 * c3 + reg,
            a0 * n0 + a1 * n1 + a2 * n2 + a3 * n3,
            b0 * n0 + b1 * n1 + b2 * n2 + b3 * n3,
            c0 * n0 + c1 * n1 + c2 * n2 + c3 * n3,
        )  # fmt: skip
        out[:] = (
            t0 + n0 - (y0 * a0 + y1 * b0 + y2 * c0),
            t1 + n1 - (y0 * a1 + y1 * b1 + y2 * c1),
            t2 + n2 - (y0 * a2 + y1 * b2 + y2 * c2),
            t3 + n3 - (y0 * a3 + y1 * b3 + y2 * c3),
        )
        return out
