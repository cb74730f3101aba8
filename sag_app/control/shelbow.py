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
        self._kp = tuple(float(k) for k in params.kp)
        self._kd = tuple(float(k) for k in params.kd)
        self.x_h = np.zeros(3)
        self.xd_h = np.zeros(3)
        self.force_h = np.zeros(3)
        self._zero = np.zeros(4)
        self._tau0 = np.zeros(4)
        self._tmp4 = np.zeros(4)
        self._y = np.zeros(3)
        self._jjt = np.zeros((3, 3))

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
        J_h = hf.jacobian(self.frame)
        hf.position_into(self.frame, self.x_h)
        np.matmul(J_h[:3], v, out=self.xd_h)
        J_sh = J_h[:3, self._v]  # a view (contiguous columns)
        # eq. 6: spring-damper at WR in H, mapped through J_shᵀ, plus h_sh (scalar maths on the
        # three components: a handful of floats, cheaper than numpy's per-call cost)
        (kx, ky, kz), (dx, dy, dz) = self._kp, self._kd
        (px, py, pz), (vx, vy, vz) = ref.p_wr_h.tolist(), ref.v_wr_h.tolist()
        (xx, xy, xz), (ux, uy, uz) = self.x_h.tolist(), self.xd_h.tolist()
        fx, fy, fz = ref.f_wr_h.tolist()  # feed-forward (a carried payload's weight), or zero
        self.force_h[:] = (
            kx * (px - xx) + dx * (vx - ux) + fx,
            ky * (py - xy) + dy * (vy - uy) + fy,
            kz * (pz - xz) + dz * (vz - uz) + fz,
        )
        np.matmul(self.force_h, J_sh, out=out)  # J_shᵀ F
        out += inp.dyn.h[self._v]
        p = self.params
        tau0, tmp = self._tau0, self._tmp4
        if q_posture is None:
            np.subtract(self._q0, q[self._q], out=tau0)
            tau0 *= p.kp_null
            np.multiply(v[self._v], p.kd_null, out=tmp)
            tau0 -= tmp
        else:
            qd_p = self._zero if qd_posture is None else qd_posture
            np.subtract(q_posture, q[self._q], out=tau0)
            tau0 *= p.kp_null_reach
            np.subtract(qd_p, v[self._v], out=tmp)
            tmp *= p.kd_null_reach
            tau0 += tmp
        self._add_null_space(J_sh, tau0, out)
        return out

    def _add_null_space(self, J_sh: FloatArray, tau0: FloatArray, out: FloatArray) -> None:
        """``out += N τ_0`` (4,): the posture torque, invisible at WR statically.

        ``N τ_0 = τ_0 − J_shᵀ (J_sh J_shᵀ + μ² I)⁻¹ J_sh τ_0``: the projector applied without
        forming it; μ² = 1e-8 m² keeps the solve finite at a stretched-arm singularity (no
        effect elsewhere).
        """
        if not tau0.any():
            return
        jjt = self._jjt
        np.matmul(J_sh, J_sh.T, out=jjt)
        np.matmul(J_sh, tau0, out=self._y)
        (a, d, e), (_, b, f), (_, _, c) = jjt.tolist()
        y0, y1, y2 = self._y.tolist()
        reg = 1e-8
        self._y[:] = solve3_sym(a + reg, d, e, b + reg, f, c + reg, y0, y1, y2)
        out += tau0
        np.matmul(self._y, J_sh, out=self._tmp4)
        out -= self._tmp4
