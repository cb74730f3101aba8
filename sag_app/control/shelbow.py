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

from sag_app.compiled import kernel
from sag_app.control.arm_params import ShelbowParams
from sag_app.control.fastmath import as_slice, solve_gram3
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
        self._kp = np.array(params.kp, dtype=np.float64)
        self._kd = np.array(params.kd, dtype=np.float64)
        self._zero4 = np.zeros(4)
        self._q_idx = np.asarray(ix.shelbow_q, dtype=np.intp).ravel()
        self._j2 = int(self._q_idx[1])  # J2's entry of q: the shoulder's singularity at 0
        self._v_idx = np.asarray(ix.shelbow_v, dtype=np.intp).ravel()
        self._gather = np.zeros((6, 4))  # the kernel's rows J_sh (3), h_sh, q_sh, q̇_sh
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
        held_posture: FloatArray | None = None,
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
            held_posture: without ``q_posture``, the posture [rad] (4,) the configured gains
                hold instead of the configured one (after a reach: ``ArmController``).
        """
        hf = inp.hf
        J_h = hf.linear_jacobian(self.frame)
        p = self.params
        moving = q_posture is not None  # τ_0 = k_p (q_p − q) + k_d (q̇_p − q̇)
        if q_posture is None:  # τ_0 = k_p (q_0 − q) − k_d q̇, k_d from posture_damping
            q_posture = self._q0 if held_posture is None else held_posture
            kp, kd = p.kp_null, p.kd_null
        else:
            kp, kd = p.kp_null_reach, p.kd_null_reach
        rate = self._zero4 if qd_posture is None else qd_posture
        _shelbow_kernel(
            self._kp, self._kd, ref.p_wr_h, ref.v_wr_h, J_h, inp.dyn.h, inp.q, inp.v,
            self._q_idx, self._v_idx, inp.dyn.frame_position(self.frame), hf.p_wb, hf.cos_yaw,
            hf.sin_yaw, q_posture, rate, kp, kd, p.kd_null_singular, p.singular_band, self._j2,
            moving, self._gather, self.x_h, self.xd_h, self.force_h, out,
        )  # fmt: skip
        return out

    @property
    def q0(self) -> FloatArray:
        """The configured null-space posture [rad] (4,) (read-only)."""
        return self._q0

    def posture_damping(self, q: FloatArray) -> float:
        """The fixed posture spring's damping [N m s/rad] at the configuration ``q``
        (pinocchio's): ``kd_null``, rising linearly within ``singular_band`` of J2 = 0 to
        ``kd_null_singular`` there (the shoulder's singularity, :class:`ShelbowParams`)."""
        p = self.params
        return float(
            _posture_damping_kernel(float(q[self._j2]), p.kd_null, p.kd_null_singular,
                                    p.singular_band)
        )  # fmt: skip


@kernel
def _posture_damping_kernel(j2: float, kd: float, kd_singular: float, band: float) -> float:
    """:meth:`ShelbowController.posture_damping` for J2 at ``j2`` [rad], compiled (numba)."""
    near = 1.0 - abs(j2) / band  # 1 at J2 = 0
    if near > 0.0:
        kd = kd + (kd_singular - kd) * near
    return kd


@kernel
def _eq6_kernel(
    k_p: FloatArray, k_d: FloatArray, p_d: FloatArray, v_d: FloatArray, x: FloatArray,
    xd: FloatArray, J_sh: FloatArray, h_sh: FloatArray, q: FloatArray, v: FloatArray,
    posture: FloatArray, posture_rate: FloatArray, kp: float, kd: float, moving: bool,
    force: FloatArray, out: FloatArray,
) -> None:  # fmt: skip
    """Eq. 6, compiled (numba): ``τ_sh = J_shᵀ F + h_sh + N τ_0`` into ``out`` (4,), ``F`` into
    ``force`` (3,). ``τ_0 = k_p (q_p − q) − k_d q̇`` for a fixed posture, ``k_p (q_p − q) +
    k_d (q̇_p − q̇)`` when ``moving``. Scalar IEEE double arithmetic in the order written."""
    # spring-damper at WR in H, mapped through J_shᵀ, plus h_sh
    fx = k_p[0] * (p_d[0] - x[0]) + k_d[0] * (v_d[0] - xd[0])
    fy = k_p[1] * (p_d[1] - x[1]) + k_d[1] * (v_d[1] - xd[1])
    fz = k_p[2] * (p_d[2] - x[2]) + k_d[2] * (v_d[2] - xd[2])
    force[0], force[1], force[2] = fx, fy, fz
    # J_sh (3, 4): the translational rows, Shelbow columns, as rows a, b, c
    a0, a1, a2, a3 = J_sh[0, 0], J_sh[0, 1], J_sh[0, 2], J_sh[0, 3]
    b0, b1, b2, b3 = J_sh[1, 0], J_sh[1, 1], J_sh[1, 2], J_sh[1, 3]
    c0, c1, c2, c3 = J_sh[2, 0], J_sh[2, 1], J_sh[2, 2], J_sh[2, 3]
    # J_shᵀ F + h_sh
    t0, t1 = a0 * fx + b0 * fy + c0 * fz + h_sh[0], a1 * fx + b1 * fy + c1 * fz + h_sh[1]
    t2, t3 = a2 * fx + b2 * fy + c2 * fz + h_sh[2], a3 * fx + b3 * fy + c3 * fz + h_sh[3]
    r0, r1, r2, r3 = posture[0], posture[1], posture[2], posture[3]
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    v0, v1, v2, v3 = v[0], v[1], v[2], v[3]
    if not moving:
        n0, n1 = (r0 - q0) * kp - v0 * kd, (r1 - q1) * kp - v1 * kd
        n2, n3 = (r2 - q2) * kp - v2 * kd, (r3 - q3) * kp - v3 * kd
    else:
        w0, w1, w2, w3 = posture_rate[0], posture_rate[1], posture_rate[2], posture_rate[3]
        n0, n1 = (r0 - q0) * kp + (w0 - v0) * kd, (r1 - q1) * kp + (w1 - v1) * kd
        n2, n3 = (r2 - q2) * kp + (w2 - v2) * kd, (r3 - q3) * kp + (w3 - v3) * kd
    if n0 == 0.0 and n1 == 0.0 and n2 == 0.0 and n3 == 0.0:  # no posture torque
        out[0], out[1], out[2], out[3] = t0, t1, t2, t3
        return
    # tau + N τ_0, the posture torque invisible at WR statically:
    # N τ_0 = τ_0 − J_shᵀ (J_sh J_shᵀ + μ² I)⁻¹ J_sh τ_0, the projector applied without
    # forming it; μ² = 1e-8 m² keeps the solve finite at a stretched-arm singularity (no
    # effect elsewhere)
    y0, y1, y2 = solve_gram3(
        J_sh,
        a0 * n0 + a1 * n1 + a2 * n2 + a3 * n3,
        b0 * n0 + b1 * n1 + b2 * n2 + b3 * n3,
        c0 * n0 + c1 * n1 + c2 * n2 + c3 * n3,
        1e-8,
    )
    out[0] = t0 + n0 - (y0 * a0 + y1 * b0 + y2 * c0)
    out[1] = t1 + n1 - (y0 * a1 + y1 * b1 + y2 * c1)
    out[2] = t2 + n2 - (y0 * a2 + y1 * b2 + y2 * c2)
    out[3] = t3 + n3 - (y0 * a3 + y1 * b3 + y2 * c3)


@kernel
def _shelbow_kernel(
    k_p: FloatArray, k_d: FloatArray, p_d: FloatArray, v_d: FloatArray, J_h: FloatArray,
    h: FloatArray, q: FloatArray, v: FloatArray, q_idx: NDArray[np.intp],
    v_idx: NDArray[np.intp], p_frame: FloatArray, p_wb: FloatArray, c: float, s: float,
    posture: FloatArray, posture_rate: FloatArray, kp: float, kd: float, kd_singular: float,
    band: float, j2: int, moving: bool, gather: FloatArray, x: FloatArray, xd: FloatArray,
    force: FloatArray, out: FloatArray,
) -> None:  # fmt: skip
    """:meth:`ShelbowController.compute` in one compiled pass (numba): WR in H ``x = R_whᵀ
    (p_wf − p_wb)`` (``R_wh = Rz(ψ)``: ``c``, ``s``), its rate ``xd = J_h v`` (each row summed
    in column order), the Shelbow's entries of ``J_h``, ``h``, ``q`` and ``v`` gathered into
    ``gather`` (6, 4), for a fixed posture the damping ``kd`` raised near J2 = 0 (``q[j2]``:
    :func:`_posture_damping_kernel`), then :func:`_eq6_kernel`."""
    if not moving:
        kd = _posture_damping_kernel(q[j2], kd, kd_singular, band)
    dx, dy = p_frame[0] - p_wb[0], p_frame[1] - p_wb[1]
    x[0], x[1], x[2] = c * dx + s * dy, c * dy - s * dx, p_frame[2] - p_wb[2]
    for r in range(3):
        total = 0.0
        for k in range(J_h.shape[1]):
            total += J_h[r, k] * v[k]
        xd[r] = total
    for k in range(4):
        j = v_idx[k]
        gather[0, k], gather[1, k], gather[2, k] = J_h[0, j], J_h[1, j], J_h[2, j]
        gather[3, k], gather[4, k], gather[5, k] = h[j], q[q_idx[k]], v[j]
    _eq6_kernel(k_p, k_d, p_d, v_d, x, xd, gather[0:3], gather[3], gather[4], gather[5],
                posture, posture_rate, kp, kd, moving, force, out)  # fmt: skip
