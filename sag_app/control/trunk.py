"""Trunk controller: the desired base wrench W_b^d of eqs. 3-4 plus model feed-forward (eq. 1).

The wrench is expressed in the world-aligned frame about the base origin, the point the
ground-force QP (eq. 2) takes moments about. PD gains act in the yaw-aligned frame (forward,
left, up), the rotation error lives on SO(3) (log map, no Euler differences), and the feed-forward
is the base rows of the whole-body model (eq. 1): ``h_b`` (gravity of the whole robot including
the arm, and the Coriolis/centrifugal coupling) plus ``M_bj q̈_j`` with ``q̈_j`` a low-passed
finite-difference estimate of the accelerations of the arm and swing-leg joints.

The height reference is the base z in the world (flat ground at z = 0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.control.inputs import ControlInput
from sag_app.control.locomotion_params import TrunkParams
from sag_app.control.references import BaseReference, GaitMode
from sag_app.robot.frames import wrap_angle

FloatArray = NDArray[np.float64]
GRAVITY = 9.81
_BUF = 56  # TrunkController's buffer: the fixed-size arrays, then four of the joints' size


def so3_log(rot: FloatArray, out: FloatArray | None = None) -> FloatArray:
    """Rotation vector (3,) of a rotation matrix: ``exp([w]x) = rot``, ``|w| <= pi``.

    Uses the antisymmetric part away from pi and the symmetric part near pi (see
    :func:`so3_log_floats`); written into ``out`` when given.
    """
    res = np.empty(3) if out is None else out
    res[:] = so3_log_floats(*rot.ravel().tolist())
    return res


@kernel
def so3_log_floats(
    r00: float, r01: float, r02: float, r10: float, r11: float, r12: float,
    r20: float, r21: float, r22: float,
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`so3_log` of the rotation given by its nine entries (row-major), on floats
    (compiled, like the wrench kernel that calls it)."""
    cos_t = min(1.0, max(-1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    v0, v1, v2 = r21 - r12, r02 - r20, r10 - r01
    theta = math.acos(cos_t)
    if theta < math.pi - 1e-3:
        k = 0.5 if theta < 1e-6 else 0.5 * theta / math.sin(theta)
        return (v0 * k, v1 * k, v2 * k)
    # near pi: sym(rot) = cos(t) I + (1 - cos(t)) a a^T; its largest diagonal entry gives the
    # best-conditioned column a a_k; the sign comes from vee = 2 sin(t) a
    if r00 >= r11 and r00 >= r22:
        a0, a1, a2 = r00 - cos_t, 0.5 * (r10 + r01), 0.5 * (r20 + r02)
    elif r11 >= r22:
        a0, a1, a2 = 0.5 * (r01 + r10), r11 - cos_t, 0.5 * (r21 + r12)
    else:
        a0, a1, a2 = 0.5 * (r02 + r20), 0.5 * (r12 + r21), r22 - cos_t
    n = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    a0, a1, a2 = a0 / n, a1 / n, a2 / n
    if a0 * v0 + a1 * v1 + a2 * v2 < 0.0:
        a0, a1, a2 = -a0, -a1, -a2
    return (a0 * theta, a1 * theta, a2 * theta)


@kernel
def _step_towards(value: float, target: float, max_step: float) -> float:
    return value + min(max_step, max(-max_step, target - value))


@kernel
def _reference_kernel(
    p_base: FloatArray, yaw: float, dt: float, vx_target: float, vy_target: float,
    yaw_rate_target: float, height: float, pitch: float, yaw_rate_ref: float, yaw_ref: float,
    pitch_ref: float, limits: FloatArray, v_ref_h: FloatArray, ref: FloatArray,
) -> tuple[float, float, float]:  # fmt: skip
    """:meth:`TrunkController.update_reference`'s shaping, compiled (numba): the velocity and
    yaw-rate references stepped towards their targets at the rate limits ``limits`` (max_accel,
    max_yaw_accel, max_pos_err, max_height_rate, max_yaw_err, max_pitch_rate), the position
    reference integrated and leashed to ``max_pos_err`` around ``p_base``, the height and pitch
    rate-limited, the yaw reference integrated and leashed to ``max_yaw_err``. Writes ``v_ref_h``
    (2,) and the rows p_ref, v_ref_w and ω_ref,z of ``ref`` (12,); returns the new
    ``(yaw_rate_ref, yaw_ref, pitch_ref)``. Scalar IEEE double arithmetic in the order written."""
    px, py = p_base[0], p_base[1]
    dv = limits[0] * dt
    vx = _step_towards(v_ref_h[0], vx_target, dv)
    vy = _step_towards(v_ref_h[1], vy_target, dv)
    yaw_rate_ref = _step_towards(yaw_rate_ref, yaw_rate_target, limits[1] * dt)
    c, s = math.cos(yaw), math.sin(yaw)
    vwx, vwy = c * vx - s * vy, s * vx + c * vy
    # integrate, then keep on the leash around the measured position
    dx = ref[0] + vwx * dt - px
    dy = ref[1] + vwy * dt - py
    n = math.hypot(dx, dy)
    max_pos_err = limits[2]
    if n > max_pos_err:
        dx, dy = dx * max_pos_err / n, dy * max_pos_err / n
    z = _step_towards(ref[2], height, limits[3] * dt)
    new_yaw = yaw_ref + yaw_rate_ref * dt
    max_yaw_err = limits[4]
    yaw_ref = yaw + min(max_yaw_err, max(-max_yaw_err, new_yaw - yaw))
    pitch_ref = _step_towards(pitch_ref, pitch, limits[5] * dt)
    ref[0], ref[1], ref[2] = px + dx, py + dy, z
    ref[6], ref[7], ref[8] = vwx, vwy, 0.0
    ref[11] = yaw_rate_ref
    v_ref_h[0], v_ref_h[1] = vx, vy
    return yaw_rate_ref, yaw_ref, pitch_ref


class TrunkController:
    """Base references (integrated, rate-limited, leashed) and the desired wrench (eqs. 3-4).

    Attributes:
        p_ref: (3,) base position reference in the world [m].
        yaw_ref: yaw reference [rad] (unwrapped).
        v_ref_h: (2,) forward/lateral velocity reference after the rate limit [m/s].
        v_ref_w: (3,) the same in world axes [m/s]; w_ref_w: (3,) angular velocity ref [rad/s].
        v_w, omega_w: (3,) measured base linear [m/s] and angular [rad/s] velocity in world
            axes at the last :meth:`compute_wrench`.
        yaw_rate_ref: yaw rate reference [rad/s].
        pitch_ref: pitch reference [rad].
        coupling_mask: (nv - 6,) 1 for the joints whose acceleration enters ``M_bj q̈_j`` (arm,
            swing legs); stance legs move with the base through the closed chain and are left
            out.
        wrench: (6,) last desired wrench [N, N m], world-aligned, about the base origin.
    """

    def __init__(self, params: TrunkParams, mass: float, n_joints: int) -> None:
        """Args:
        params: gains and reference shaping.
        mass: total robot mass [kg], used when the model feed-forward is off.
        n_joints: number of actuated joints nv - 6 (for the acceleration estimate).
        """
        self.params = params
        self.mass = mass
        # every array of the controller is a view on one buffer (the compiled step takes it
        # whole, see _BUF): rows p, (rotation: its error is computed on SO(3)), v, omega of the
        # references and the measured state, the gains (rows kp_lin, kp_rot, kd_lin, kd_rot),
        # the rate limits, the velocity reference, the wrench, the feed-forward and the
        # joint-acceleration filter's arrays
        n = n_joints
        buf = self._buf = np.zeros(_BUF + 4 * n)
        self._ref, self._meas = buf[0:12].reshape(4, 3), buf[12:24].reshape(4, 3)
        self.p_ref, self.v_ref_w, self.w_ref_w = self._ref[0], self._ref[2], self._ref[3]
        self.v_w, self.omega_w = self._meas[2], self._meas[3]
        self._ref_flat, self._meas_flat = buf[0:12], buf[12:24]
        self._gains = buf[24:36].reshape(4, 3)
        self._gains[:] = (params.kp_lin, params.kp_rot, params.kd_lin, params.kd_rot)
        self._limits = buf[36:42]
        self._limits[:] = (params.max_accel, params.max_yaw_accel, params.max_pos_err,
                           params.max_height_rate, params.max_yaw_err,
                           params.max_pitch_rate)  # fmt: skip
        self.v_ref_h = buf[42:44]
        self.wrench = buf[44:50]
        self._ff = buf[50:56]
        self._qdd, self.coupling_mask = buf[_BUF : _BUF + n], buf[_BUF + n : _BUF + 2 * n]
        self._qdd_masked, self._v_prev = buf[_BUF + 2 * n : _BUF + 3 * n], buf[_BUF + 3 * n :]
        self.coupling_mask[:] = 1.0
        self.yaw_ref = 0.0
        self.yaw_rate_ref = 0.0
        self.pitch_ref = 0.0
        self._initialised = False

    def reset(self, p_base: FloatArray, yaw: float, height: float, pitch: float) -> None:
        """Take the measured pose as the reference (no jump at start)."""
        self.p_ref[:] = p_base
        self.p_ref[2] = height
        self.yaw_ref = yaw
        self.pitch_ref = pitch
        self.v_ref_h[:] = 0.0
        self.yaw_rate_ref = 0.0
        self._initialised = True

    def update_reference(
        self, ref: BaseReference, p_base: FloatArray, yaw: float, dt: float
    ) -> None:
        """Shape the commanded references and integrate the position and yaw references.

        Velocities are in the yaw frame of the measured base; standing ignores velocity
        commands. The references are kept on a leash around the measured pose so that a push
        does not wind them up. The targets are read here, the shaping is
        :func:`_reference_kernel` (compiled).
        """
        if not self._initialised:
            self.reset(p_base, yaw, float(p_base[2]), 0.0)
        trot = ref.gait is GaitMode.TROT
        self.yaw_rate_ref, self.yaw_ref, self.pitch_ref = _reference_kernel(
            p_base, yaw, dt, ref.v_forward if trot else 0.0, ref.v_lateral if trot else 0.0,
            self._yaw_rate_target(ref, trot), ref.height, ref.pitch, self.yaw_rate_ref,
            self.yaw_ref, self.pitch_ref, self._limits, self.v_ref_h, self._ref_flat,
        )  # fmt: skip

    def _yaw_rate_target(self, ref: BaseReference, trot: bool) -> float:
        """Commanded yaw rate; a heading target is tracked at a capped rate; none standing."""
        p = self.params
        if not trot:
            return 0.0
        if ref.heading is not None:  # (a scale of 1 leaves every float as it is)
            err = wrap_angle(ref.heading - self.yaw_ref)
            cap = p.max_yaw_rate * ref.turn_scale
            return min(cap, max(-cap, p.heading_gain * err))
        return ref.yaw_rate * ref.turn_scale

    def step(self, ref: BaseReference, inp: ControlInput, dt: float) -> FloatArray:
        """:meth:`update_reference` then :meth:`compute_wrench`, in one compiled call
        (:func:`_trunk_step_kernel`); returns the wrench."""
        hf = inp.hf
        if not self._initialised:
            self.reset(hf.p_wb, hf.yaw, float(hf.p_wb[2]), 0.0)
        trot = ref.gait is GaitMode.TROT
        ff_mode, scale, keep = self._feed_forward_mode(dt)
        self.yaw_rate_ref, self.yaw_ref, self.pitch_ref = _trunk_step_kernel(
            hf.R_wb, inp.v, hf.p_wb, hf.yaw, hf.cos_yaw, hf.sin_yaw, dt,
            ref.v_forward if trot else 0.0, ref.v_lateral if trot else 0.0,
            self._yaw_rate_target(ref, trot), ref.height, ref.pitch, self.yaw_rate_ref,
            self.yaw_ref, self.pitch_ref, inp.dyn.M, inp.dyn.h, ff_mode, scale, keep,
            self.mass * GRAVITY, self._buf,
        )  # fmt: skip
        return self.wrench

    def _feed_forward_mode(self, dt: float) -> tuple[int, float, float]:
        """What the wrench adds (see :meth:`_feed_forward`) and the filter's ``(alpha / dt,
        1 − alpha)``."""
        p = self.params
        if not p.coupling_comp:
            return 0, 0.0, 1.0
        if p.accel_filter_hz > 0.0 and dt > 0.0:
            alpha = min(1.0, 2.0 * math.pi * p.accel_filter_hz * dt)
            return 2, alpha / dt, 1.0 - alpha
        return 1, 0.0, 1.0

    def compute_wrench(self, inp: ControlInput, dt: float) -> FloatArray:
        """Desired wrench W_b^d (6,) about the base origin, world-aligned (eqs. 3-4 + eq. 1).

        Args:
            inp: this tick's input: the base pose ``R_wb``, ``p_wb`` and the yaw frame
                ``R_wh = Rz(ψ)`` from its Horizontal Frame; ``M_bj`` (base rows of the mass
                matrix, joint columns, base-local convention) and ``h_b`` (base rows of the
                nonlinear effects) from its dynamics; the base twist and joint rates from ``v``.
            dt: time since the last call [s].

        Returns:
            The wrench (owned by the controller, overwritten next call). :attr:`v_w` and
            :attr:`omega_w` then hold the measured base velocity in world axes.
        """
        hf = inp.hf
        ff_mode, scale, keep = self._feed_forward_mode(dt)
        _trunk_kernel(
            hf.R_wb, inp.v, hf.p_wb, self._ref_flat, self.yaw_ref, self.pitch_ref, hf.cos_yaw,
            hf.sin_yaw, self._gains, inp.dyn.M, inp.dyn.h, ff_mode, scale, keep,
            self.mass * GRAVITY, self._v_prev, self._qdd, self.coupling_mask, self._qdd_masked,
            self._ff, self._meas_flat, self.wrench,
        )  # fmt: skip
        return self.wrench

    def _feed_forward(self, m_bj: FloatArray, v_joints: FloatArray, dt: float) -> int:
        """Whole-body coupling on the base (eq. 1, base rows), ``h_b + M_bj q̈_j``: its ``M_bj
        q̈_j`` into ``_ff``, with ``q̈_j`` a first-order low-pass of the finite-difference joint
        accelerations. Returns what the wrench adds: 0 nothing (``coupling_comp`` off: the
        weight instead), 1 ``h_b`` alone (no filter or no time step), 2 ``h_b + _ff``.

        The reference of :func:`_trunk_kernel`'s feed-forward (which :meth:`compute_wrench`
        runs), kept for the tests that compare the two."""
        if not self.params.coupling_comp:
            return 0
        mode = 1
        if self.params.accel_filter_hz > 0.0 and dt > 0.0:
            alpha = min(1.0, 2.0 * math.pi * self.params.accel_filter_hz * dt)
            tmp = self._qdd_masked
            _filter_kernel(v_joints, self._v_prev, alpha / dt, 1.0 - alpha, self._qdd,
                           self.coupling_mask, tmp)  # fmt: skip
            np.matmul(m_bj, tmp, out=self._ff)  # numpy's matmul (its rounding)
            mode = 2
        np.copyto(self._v_prev, v_joints)
        return mode


@kernel
def _wrench_kernel(
    R_wb: FloatArray, v: FloatArray, p_wb: FloatArray, ref: FloatArray, yaw_ref: float,
    pitch_ref: float, c: float, s: float, gains: FloatArray, ff: FloatArray, h: FloatArray,
    ff_mode: int, weight: float, meas: FloatArray, wrench: FloatArray,
) -> None:  # fmt: skip
    """:meth:`TrunkController.compute_wrench`'s arithmetic, compiled (numba): eqs. 3-4 in the
    yaw frame ``Rz(ψ)`` (``c``, ``s``), plus the feed-forward in base axes: by ``ff_mode``
    (:meth:`TrunkController._feed_forward`) the weight (0), ``h`` (1, the base rows of the
    nonlinear effects) or ``ff + h`` (2). Writes the measured base pose and twist in world axes into
    ``meas`` (12,) (rows p, unused, v, ω) and the wrench into ``wrench`` (6,). Scalar IEEE
    double arithmetic in the order written, as it was on Python floats (bit-identical)."""
    r00, r01, r02 = R_wb[0, 0], R_wb[0, 1], R_wb[0, 2]
    r10, r11, r12 = R_wb[1, 0], R_wb[1, 1], R_wb[1, 2]
    r20, r21, r22 = R_wb[2, 0], R_wb[2, 1], R_wb[2, 2]
    vb0, vb1, vb2, wb0, wb1, wb2 = v[0], v[1], v[2], v[3], v[4], v[5]
    px, py, pz = p_wb[0], p_wb[1], p_wb[2]
    # R_wb [v_b, omega_b]: the measured base velocity in world axes
    vx = r00 * vb0 + r01 * vb1 + r02 * vb2
    vy = r10 * vb0 + r11 * vb1 + r12 * vb2
    vz = r20 * vb0 + r21 * vb1 + r22 * vb2
    wx = r00 * wb0 + r01 * wb1 + r02 * wb2
    wy = r10 * wb0 + r11 * wb1 + r12 * wb2
    wz = r20 * wb0 + r21 * wb1 + r22 * wb2
    meas[0], meas[1], meas[2] = px, py, pz
    meas[3], meas[4], meas[5] = 0.0, 0.0, 0.0
    meas[6], meas[7], meas[8] = vx, vy, vz
    meas[9], meas[10], meas[11] = wx, wy, wz
    # the rotation error on SO(3): log(R_d R_wbᵀ), R_d = Rz(yaw_ref) Ry(pitch_ref)
    cy, sy = math.cos(yaw_ref), math.sin(yaw_ref)
    cp, sp = math.cos(pitch_ref), math.sin(pitch_ref)
    d00, d01, d02, d10, d11, d12 = cy * cp, -sy, cy * sp, sy * cp, cy, sy * sp
    d20, d22 = -sp, cp
    erx, ery, erz = so3_log_floats(
        d00 * r00 + d01 * r01 + d02 * r02, d00 * r10 + d01 * r11 + d02 * r12,
        d00 * r20 + d01 * r21 + d02 * r22,
        d10 * r00 + d11 * r01 + d12 * r02, d10 * r10 + d11 * r11 + d12 * r12,
        d10 * r20 + d11 * r21 + d12 * r22,
        d20 * r00 + d22 * r02, d20 * r10 + d22 * r12, d20 * r20 + d22 * r22,
    )  # fmt: skip
    # eqs. 3-4 with diagonal gains in the yaw frame R_wh = Rz(ψ): K R_whᵀ e + D R_whᵀ ė,
    # mapped back by R_wh
    kpx, kpy, kpz = gains[0, 0], gains[0, 1], gains[0, 2]
    krx, kry, krz = gains[1, 0], gains[1, 1], gains[1, 2]
    kvx, kvy, kvz = gains[2, 0], gains[2, 1], gains[2, 2]
    kwx, kwy, kwz = gains[3, 0], gains[3, 1], gains[3, 2]
    epx, epy, epz = ref[0] - px, ref[1] - py, ref[2] - pz
    evx, evy, evz = ref[6] - vx, ref[7] - vy, ref[8] - vz
    ewx, ewy, ewz = ref[9] - wx, ref[10] - wy, ref[11] - wz
    fx = kpx * (c * epx + s * epy) + kvx * (c * evx + s * evy)
    fy = kpy * (c * epy - s * epx) + kvy * (c * evy - s * evx)
    tx = krx * (c * erx + s * ery) + kwx * (c * ewx + s * ewy)
    ty = kry * (c * ery - s * erx) + kwy * (c * ewy - s * ewx)
    if ff_mode == 0:  # no model feed-forward: the weight only
        wrench[0] = c * fx - s * fy
        wrench[1] = s * fx + c * fy
        wrench[2] = kpz * epz + kvz * evz + weight
        wrench[3] = c * tx - s * ty
        wrench[4] = s * tx + c * ty
        wrench[5] = krz * erz + kwz * ewz
        return
    if ff_mode == 2:
        f0, f1, f2 = ff[0] + h[0], ff[1] + h[1], ff[2] + h[2]
        f3, f4, f5 = ff[3] + h[3], ff[4] + h[4], ff[5] + h[5]
    else:
        f0, f1, f2, f3, f4, f5 = h[0], h[1], h[2], h[3], h[4], h[5]
    # plus the feed-forward in world axes, R_wb [f_b; t_b]
    wrench[0] = c * fx - s * fy + (r00 * f0 + r01 * f1 + r02 * f2)
    wrench[1] = s * fx + c * fy + (r10 * f0 + r11 * f1 + r12 * f2)
    wrench[2] = kpz * epz + kvz * evz + (r20 * f0 + r21 * f1 + r22 * f2)
    wrench[3] = c * tx - s * ty + (r00 * f3 + r01 * f4 + r02 * f5)
    wrench[4] = s * tx + c * ty + (r10 * f3 + r11 * f4 + r12 * f5)
    wrench[5] = krz * erz + kwz * ewz + (r20 * f3 + r21 * f4 + r22 * f5)


@kernel
def _filter_kernel(
    v: FloatArray, v_prev: FloatArray, scale: float, keep: float, qdd: FloatArray,
    mask: FloatArray, out: FloatArray,
) -> None:  # fmt: skip
    """The joint-acceleration low-pass of the feed-forward, compiled (numba; elementwise):
    ``q̈ ← keep q̈ + scale (v − v_prev)``, ``out = mask ⊙ q̈``."""
    for k in range(v.shape[0]):
        qdd[k] = qdd[k] * keep + (v[k] - v_prev[k]) * scale
        out[k] = qdd[k] * mask[k]


@kernel
def _trunk_kernel(
    R_wb: FloatArray, v: FloatArray, p_wb: FloatArray, ref: FloatArray, yaw_ref: float,
    pitch_ref: float, c: float, s: float, gains: FloatArray, M: FloatArray, h: FloatArray,
    ff_mode: int, scale: float, keep: float, weight: float, v_prev: FloatArray,
    qdd: FloatArray, mask: FloatArray, qdd_masked: FloatArray, ff: FloatArray,
    meas: FloatArray, wrench: FloatArray,
) -> None:  # fmt: skip
    """:meth:`TrunkController.compute_wrench` in one compiled pass (numba): the feed-forward of
    :meth:`TrunkController._feed_forward` by ``ff_mode`` (2: the acceleration low-pass
    :func:`_filter_kernel` with ``scale``, ``keep`` and ``ff = M_bj (mask ⊙ q̈)``, ``M_bj``
    the base rows and joint columns of ``M``, each row summed in column order; 1 and 2 also
    keep the joint rates in ``v_prev``), then :func:`_wrench_kernel`."""
    n = v_prev.shape[0]
    if ff_mode == 2:
        for k in range(n):
            qdd[k] = qdd[k] * keep + (v[6 + k] - v_prev[k]) * scale
            qdd_masked[k] = qdd[k] * mask[k]
        for r in range(6):
            total = 0.0
            for k in range(n):
                total += M[r, 6 + k] * qdd_masked[k]
            ff[r] = total
    if ff_mode >= 1:
        for k in range(n):
            v_prev[k] = v[6 + k]
    _wrench_kernel(R_wb, v, p_wb, ref, yaw_ref, pitch_ref, c, s, gains, ff, h, ff_mode,
                   weight, meas, wrench)  # fmt: skip


@kernel
def _trunk_step_kernel(
    R_wb: FloatArray, v: FloatArray, p_wb: FloatArray, yaw: float, c: float, s: float,
    dt: float, vx_target: float, vy_target: float, yaw_rate_target: float, height: float,
    pitch: float, yaw_rate_ref: float, yaw_ref: float, pitch_ref: float, M: FloatArray,
    h: FloatArray, ff_mode: int, scale: float, keep: float, weight: float, buf: FloatArray,
) -> tuple[float, float, float]:  # fmt: skip
    """:meth:`TrunkController.step`, compiled (numba): :func:`_reference_kernel` then
    :func:`_trunk_kernel` on the views of the controller's buffer ``buf`` (its layout in
    :class:`TrunkController`'s constructor). Returns ``(yaw_rate_ref, yaw_ref, pitch_ref)``."""
    n = (buf.shape[0] - _BUF) // 4
    ref = buf[0:12]
    yaw_rate_ref, yaw_ref, pitch_ref = _reference_kernel(
        p_wb, yaw, dt, vx_target, vy_target, yaw_rate_target, height, pitch, yaw_rate_ref,
        yaw_ref, pitch_ref, buf[36:42], buf[42:44], ref,
    )  # fmt: skip
    _trunk_kernel(
        R_wb, v, p_wb, ref, yaw_ref, pitch_ref, c, s, buf[24:36].reshape(4, 3), M, h, ff_mode,
        scale, keep, weight, buf[_BUF + 3 * n :], buf[_BUF : _BUF + n],
        buf[_BUF + n : _BUF + 2 * n], buf[_BUF + 2 * n : _BUF + 3 * n], buf[50:56], buf[12:24],
        buf[44:50],
    )  # fmt: skip
    return yaw_rate_ref, yaw_ref, pitch_ref
