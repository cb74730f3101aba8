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


def _dot4(a: list[float], b: list[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]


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
        J_sh = J_h[:, self._v].tolist()  # (3, 4): translational rows, Shelbow columns
        j0, j1, j2 = J_sh
        h = inp.dyn.h[self._v].tolist()
        tau = [j0[k] * fx + j1[k] * fy + j2[k] * fz + h[k] for k in range(4)]  # J_shᵀ F + h_sh
        p = self.params
        qs, vs = q[self._q].tolist(), v[self._v].tolist()
        if q_posture is None:
            kp, kd = p.kp_null, p.kd_null
            tau0 = [(q0 - qk) * kp - vk * kd for q0, qk, vk in zip(self._q0_f, qs, vs, strict=True)]
        else:
            kp, kd = p.kp_null_reach, p.kd_null_reach
            qd_p = (0.0,) * 4 if qd_posture is None else qd_posture.tolist()
            tau0 = [
                (q0 - qk) * kp + (qd0 - vk) * kd
                for q0, qk, qd0, vk in zip(q_posture.tolist(), qs, qd_p, vs, strict=True)
            ]
        out[:] = self._add_null_space(J_sh, tau0, tau)
        return out

    def _add_null_space(
        self, J_sh: list[list[float]], tau0: list[float], tau: list[float]
    ) -> list[float]:
        """``tau + N τ_0`` (4,): the posture torque, invisible at WR statically.

        ``N τ_0 = τ_0 − J_shᵀ (J_sh J_shᵀ + μ² I)⁻¹ J_sh τ_0``: the projector applied without
        forming it; μ² = 1e-8 m² keeps the solve finite at a stretched-arm singularity (no
        effect elsewhere). ``J_sh`` (3, 4) as rows of floats.
        """
        if not any(tau0):
            return tau
        j0, j1, j2 = J_sh
        dot = _dot4
        reg = 1e-8
        y0, y1, y2 = solve3_sym(
            dot(j0, j0) + reg, dot(j0, j1), dot(j0, j2), dot(j1, j1) + reg, dot(j1, j2),
            dot(j2, j2) + reg, dot(j0, tau0), dot(j1, tau0), dot(j2, tau0),
        )  # fmt: skip
        return [tau[k] + tau0[k] - (y0 * j0[k] + y1 * j1[k] + y2 * j2[k]) for k in range(4)]
