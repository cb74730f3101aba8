"""The Horizontal Frame H (paper Sec. II-D): base origin, xy horizontal, x = base x projected.

``R_wh = Rz(ψ)`` with ψ the yaw of the base x axis, ``ψ = atan2(a_y, a_x)``, ``a = R_wb e_x``;
so base roll and pitch do not enter the arm impedance. For a frame F of the robot:

* position ``p_h = R_whᵀ (p_wf − p_wb)``;
* velocity ``ṗ_h = J_h,lin v`` (the rate of change of H coordinates, the frame's own motion
  included), with
  ``J_h,lin = R_whᵀ (J_f,lin − J_b,lin) − R_whᵀ [e_z]× (p_wf − p_wb) ∂ψ/∂v``;
* angular velocity relative to H, in H axes: ``ω_h = R_whᵀ (ω_f − ψ̇ e_z)``,
  ``J_h,ang = R_whᵀ (J_f,ang − e_z ∂ψ/∂v)``.

``∂ψ/∂v`` follows from ``ȧ = ω_w × a``: ``ψ̇ = ω_z − a_z (a_x ω_x + a_y ω_y) / (a_x² + a_y²)``
with ``ω_w = R_wb ω_b`` (pinocchio's base angular velocity is in the base frame).
The arm-joint columns of ``J_h`` are simply the world Jacobian rotated by ``R_whᵀ``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.errors import SagError
from sag_app.robot.dynamics import RobotDynamics, _lwa_kernel

__all__ = ["HorizontalFrame"]

FloatArray = NDArray[np.float64]


class HorizontalFrame:
    """The Horizontal Frame at one state, and frame quantities expressed in it.

    Call :meth:`update` once per tick after :meth:`RobotDynamics.update`; the accessors then
    read the cached pose. Returned arrays are internal buffers, valid until the next update.

    Args:
        nv: size of the generalised velocity of the robot model.
    """

    def __init__(self, nv: int) -> None:
        self.R_wh = np.eye(3)
        self._R_wh_flat = self.R_wh.reshape(9)  # a view
        self.p_wb = np.zeros(3)
        self.yaw = 0.0
        self.cos_yaw, self.sin_yaw = 1.0, 0.0  # of :attr:`yaw`, as Python floats
        self.yaw_row = np.zeros(nv)  # ∂ψ/∂v (nv,)
        self._R_wb = np.eye(3)
        self._row_w = np.array([0.0, 0.0, 1.0])  # ∂ψ/∂ω_w
        self._jac: dict[int, FloatArray] = {}
        self._jac_stamp: dict[int, int] = {}
        self._lin: dict[int, FloatArray] = {}
        self._lin_stamp: dict[int, int] = {}
        self._stamp = 0
        self._work = np.zeros((6, nv))  # J_w with the base-column terms of J_h applied
        # views on the buffers, made once: the linear and angular rows of the work array, R_whᵀ
        # and the ω_w columns of ∂ψ/∂v
        self._work_lin, self._work_ang = self._work[:3], self._work[3:]
        self._R_hw = self.R_wh.T
        self._yaw_row_w = self.yaw_row[3:6]
        self._corr_yaw = np.zeros(3)  # the base term of ω_h's z row, −∂ψ/∂ω_b
        self._dyn: RobotDynamics | None = None

    def update(self, dyn: RobotDynamics) -> None:
        """Read the base pose from ``dyn`` (already updated for this tick).

        The one yaw computation of the tick: the locomotion layers read :attr:`yaw` and
        :attr:`R_wh` from here.
        """
        # views on the dynamics' base pose (updated in place by every dynamics update)
        self._R_wb = dyn.base_rotation
        self.p_wb = dyn.base_position
        self.yaw, self.cos_yaw, self.sin_yaw = _update_kernel(
            self._R_wb, self._R_wh_flat, self._row_w, self.yaw_row, self._corr_yaw
        )
        self._dyn = dyn
        self._stamp += 1

    @property
    def R_wb(self) -> FloatArray:  # noqa: N802 (rotation names carry their frames)
        """Base orientation ``R_wb`` (3, 3) at the last update."""
        return self._R_wb

    def rotate_in(self, vec_w: FloatArray) -> FloatArray:
        """A world vector (3,) in H axes, ``R_whᵀ vec_w`` (no translation)."""
        out: FloatArray = self.R_wh.T @ vec_w
        return out

    def to_world(self, p_h: FloatArray) -> FloatArray:
        """A point given in H [m] (3,) in world coordinates, ``p_wb + R_wh p_h``."""
        out: FloatArray = self.p_wb + self.R_wh @ p_h
        return out

    def position(self, frame: int) -> FloatArray:
        """Origin of the pinocchio ``frame`` in H [m], (3,)."""
        dyn = self._require()
        out: FloatArray = self.R_wh.T @ (dyn.frame_position(frame) - self.p_wb)
        return out

    def position_into(self, frame: int, out: FloatArray) -> FloatArray:
        """:meth:`position` written into ``out`` (3,) (no allocation; scalar maths)."""
        dyn = self._require()
        fx, fy, fz = dyn.frame_position(frame).tolist()
        bx, by, bz = self.p_wb.tolist()
        dx, dy = fx - bx, fy - by
        c, s = self.cos_yaw, self.sin_yaw
        out[:] = (c * dx + s * dy, c * dy - s * dx, fz - bz)  # R_whᵀ (p_wf − p_wb), R_wh = Rz(ψ)
        return out

    def rotation(self, frame: int) -> FloatArray:
        """Orientation ``R_hf = R_whᵀ R_wf`` (3, 3)."""
        dyn = self._require()
        out: FloatArray = self.R_wh.T @ dyn.frame_rotation(frame)
        return out

    def jacobian(self, frame: int) -> FloatArray:
        """``J_h`` (6, nv): ``[ṗ_h; ω_h] = J_h v`` (module doc), cached per update."""
        dyn = self._require()
        if self._jac_stamp.get(frame) == self._stamp:
            return self._jac[frame]
        J_w = dyn.jacobian(frame)
        J_h = self._jac.get(frame)
        if J_h is None:
            J_h = self._jac[frame] = np.empty_like(J_w)
        # J_h = blockdiag(R_whᵀ, R_whᵀ) (J_w − base terms); the base terms live in the six base
        # columns only (∂ψ/∂v is zero elsewhere), so they are applied to that block
        work_ang = self._work_ang
        self._linear_rows_into(dyn, frame, J_w)
        np.copyto(work_ang, J_w[3:])
        work_ang[2, 3:6] += self._corr_yaw
        r_t = self._R_hw
        np.matmul(r_t, self._work_lin, out=J_h[:3])
        np.matmul(r_t, work_ang, out=J_h[3:])
        self._jac_stamp[frame] = self._stamp
        return J_h

    def linear_jacobian(self, frame: int) -> FloatArray:
        """The linear rows (3, nv) of :meth:`jacobian` (``ṗ_h = J v``), cached per update: what
        the arm layers read, without the angular rows."""
        dyn = self._require()
        if self._lin_stamp.get(frame) == self._stamp:
            return self._lin[frame]
        J_h = self._lin.get(frame)
        if J_h is None:
            J_h = self._lin[frame] = np.empty((3, self._work.shape[1]))
        p, cols, counts, _ = dyn.jacobian_inputs(frame)  # its rows straight from data.J
        _world_linear_jacobian_kernel(dyn.joint_jacobians, p, cols, counts, self._R_wb,
                                      self.p_wb, self.yaw_row, self.R_wh, self._work,
                                      J_h)  # fmt: skip
        self._lin_stamp[frame] = self._stamp
        return J_h

    def _linear_rows_into(self, dyn: RobotDynamics, frame: int, J_w: FloatArray) -> None:
        """The work array's linear rows (3, nv) = those of ``J_w`` less the base terms, in world
        axes: the base origin's velocity ``R_wb v_b`` and ``[e_z]x p_rel ∂ψ/∂v`` (module doc)."""
        _linear_rows_kernel(J_w, self._R_wb, dyn.frame_position(frame), self.p_wb,
                            self.yaw_row, self._work)  # fmt: skip

    def _require(self) -> RobotDynamics:
        if self._dyn is None:
            raise SagError("HorizontalFrame.update() must be called first")
        return self._dyn


@kernel
def _linear_rows_kernel(
    J_w: FloatArray, R_wb: FloatArray, p_frame: FloatArray, p_wb: FloatArray,
    yaw_row: FloatArray, work: FloatArray,
) -> None:  # fmt: skip
    """:meth:`HorizontalFrame._linear_rows_into`, compiled (numba; elementwise): ``work[:3] =
    J_w[:3]`` less ``R_wb`` in the base's linear columns and less ``[e_z]x p_rel ∂ψ/∂ω_b`` in
    its angular columns (``∂ψ/∂ω_b`` = ``yaw_row[3:6]``, ``p_rel`` the frame's position
    relative to the base)."""
    for r in range(3):
        for c in range(J_w.shape[1]):
            work[r, c] = J_w[r, c]
    for r in range(3):
        for c in range(3):
            work[r, c] = work[r, c] - R_wb[r, c]  # base origin velocity R_wb v_b
    px, py = p_frame[0] - p_wb[0], p_frame[1] - p_wb[1]
    for c in range(3):
        y = yaw_row[3 + c]
        work[0, 3 + c] += py * y
        work[1, 3 + c] += -px * y


@kernel
def _update_kernel(
    R_wb: FloatArray, R_wh: FloatArray, row_w: FloatArray, yaw_row: FloatArray,
    corr_yaw: FloatArray,
) -> tuple[float, float, float]:  # fmt: skip
    """:meth:`HorizontalFrame.update`'s arithmetic, compiled (numba): ``ψ`` of ``a = R_wb e_x``,
    ``R_wh = Rz(ψ)`` into ``R_wh`` (9,) (row-major), ``∂ψ/∂ω_w`` into ``row_w`` (3,), ``∂ψ/∂ω_b
    = row_w R_wb`` into ``yaw_row[3:6]`` (each entry summed in row order) and its negative into
    ``corr_yaw`` (3,). Returns ``(ψ, cos ψ, sin ψ)``."""
    a0, a1, a2 = R_wb[0, 0], R_wb[1, 0], R_wb[2, 0]
    n2 = a0 * a0 + a1 * a1
    yaw = math.atan2(a1, a0)
    c, s = math.cos(yaw), math.sin(yaw)
    R_wh[0], R_wh[1], R_wh[2] = c, -s, 0.0
    R_wh[3], R_wh[4], R_wh[5] = s, c, 0.0
    R_wh[6], R_wh[7], R_wh[8] = 0.0, 0.0, 1.0
    row_w[0], row_w[1] = -a2 * a0 / n2, -a2 * a1 / n2
    w0, w1, w2 = row_w[0], row_w[1], row_w[2]
    for k in range(3):
        y = w0 * R_wb[0, k] + w1 * R_wb[1, k] + w2 * R_wb[2, k]
        yaw_row[3 + k] = y
        corr_yaw[k] = -y
    return yaw, c, s


@kernel
def _world_linear_jacobian_kernel(
    J: FloatArray, p_frame: FloatArray, cols: NDArray[np.intp], counts: NDArray[np.intp],
    R_wb: FloatArray, p_wb: FloatArray, yaw_row: FloatArray, R_wh: FloatArray, work: FloatArray,
    out: FloatArray,
) -> None:  # fmt: skip
    """:meth:`HorizontalFrame.linear_jacobian` from pinocchio's joint Jacobians ``J`` (compiled,
    numba): the frame's LOCAL_WORLD_ALIGNED linear rows (:func:`_lwa_kernel`, ``p_frame`` (1,
    3)) into ``work[:3]``, less the base terms, rotated by ``R_whᵀ`` into ``out`` (3, nv)."""
    _lwa_kernel(J, p_frame, cols, counts, 3, work[0:3])
    px, py = p_frame[0, 0] - p_wb[0], p_frame[0, 1] - p_wb[1]
    for r in range(3):
        for c in range(3):
            work[r, c] = work[r, c] - R_wb[r, c]  # base origin velocity R_wb v_b
    for c in range(3):
        y = yaw_row[3 + c]
        work[0, 3 + c] += py * y
        work[1, 3 + c] += -px * y
    for r in range(3):
        for c in range(out.shape[1]):
            out[r, c] = R_wh[0, r] * work[0, c] + R_wh[1, r] * work[1, c] + R_wh[2, r] * work[2, c]
