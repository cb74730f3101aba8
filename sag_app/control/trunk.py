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
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from sag_app.control.inputs import ControlInput
from sag_app.control.locomotion_params import TrunkParams
from sag_app.control.references import BaseReference, GaitMode

FloatArray = NDArray[np.float64]
GRAVITY = 9.81


def rot_z(yaw: float) -> FloatArray:
    """Rotation (3, 3) about +z by ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(pitch: float) -> FloatArray:
    """Rotation (3, 3) about +y by ``pitch`` [rad] (positive: nose down)."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_zy(yaw: float, pitch: float, out: FloatArray | None = None) -> FloatArray:
    """``rot_z(yaw) @ rot_y(pitch)`` (3, 3) in closed form (into ``out`` when given)."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    flat = (cy * cp, -sy, cy * sp, sy * cp, cy, sy * sp, -sp, 0.0, cp)
    if out is None:
        return np.array(flat).reshape(3, 3)
    out.reshape(9)[:] = flat
    return out


def yaw_of(rot: FloatArray) -> float:
    """Heading of the body x axis projected on the ground plane [rad]."""
    return math.atan2(rot[1, 0], rot[0, 0])


_Angle = TypeVar("_Angle", float, FloatArray)


def wrap_angle(a: _Angle) -> _Angle:
    """Angle (or an array of angles) wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def so3_log(rot: FloatArray, out: FloatArray | None = None) -> FloatArray:
    """Rotation vector (3,) of a rotation matrix: ``exp([w]x) = rot``, ``|w| <= pi``.

    Uses the antisymmetric part away from pi and the symmetric part near pi. Scalar maths on
    the nine entries (no temporary arrays); written into ``out`` when given.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot.ravel().tolist()
    cos_t = min(1.0, max(-1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    vee = (r21 - r12, r02 - r20, r10 - r01)
    theta = math.acos(cos_t)
    if theta < math.pi - 1e-3:
        k = 0.5 if theta < 1e-6 else 0.5 * theta / math.sin(theta)
        res = np.empty(3) if out is None else out
        res[:] = (vee[0] * k, vee[1] * k, vee[2] * k)
        return res
    # near pi: sym(rot) = cos(t) I + (1 - cos(t)) a a^T; its largest diagonal entry gives the
    # best-conditioned column a a_k; the sign comes from vee = 2 sin(t) a
    sym = 0.5 * (rot + rot.T)
    k_col = int(np.argmax(np.diag(sym)))
    axis = sym[:, k_col] - cos_t * np.eye(3)[k_col]
    axis /= np.linalg.norm(axis)
    if axis @ np.array(vee) < 0.0:
        axis = -axis
    res = np.empty(3) if out is None else out
    np.multiply(axis, theta, out=res)
    return res


def _step_towards(value: float, target: float, max_step: float) -> float:
    return value + min(max_step, max(-max_step, target - value))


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
        # rows: p, (rotation: its error is computed on SO(3)), v, omega; references, measured
        self._ref = np.zeros((4, 3))
        self._meas = np.zeros((4, 3))
        self.p_ref, self.v_ref_w, self.w_ref_w = self._ref[0], self._ref[2], self._ref[3]
        self.v_w, self.omega_w = self._meas[2], self._meas[3]
        self._ref_p_v = self._ref[0::2]  # rows p_ref, v_ref_w
        self.yaw_ref = 0.0
        self.v_ref_h = np.zeros(2)
        self.yaw_rate_ref = 0.0
        self.pitch_ref = 0.0
        self.wrench = np.zeros(6)
        self._initialised = False
        self._gains = np.array([params.kp_lin, params.kp_rot, params.kd_lin, params.kd_rot])
        self._err = np.zeros((4, 3))
        self._err_h = np.zeros((4, 3))
        self._err_h_k, self._err_h_d = self._err_h[0:2], self._err_h[2:4]  # K e, D ė rows
        self._pd_h = np.zeros((2, 3))
        self._rot_d = np.eye(3)
        self._rot_err = np.eye(3)
        self._qdd = np.zeros(n_joints)
        self.coupling_mask = np.ones(n_joints)
        self._qdd_masked = np.zeros(n_joints)
        self._ff = np.zeros(6)
        self._ff_w = np.zeros((2, 3))
        self._wrench_2x3 = self.wrench.reshape(2, 3)
        self._v_prev = np.zeros(n_joints)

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
        does not wind them up. Scalar maths on Python floats (a handful of values).
        """
        p = self.params
        px, py, pz = p_base.tolist()
        if not self._initialised:
            self.reset(p_base, yaw, pz, 0.0)
        trot = ref.gait is GaitMode.TROT
        dv = p.max_accel * dt
        vx0, vy0 = self.v_ref_h.tolist()
        vx = _step_towards(vx0, ref.v_forward if trot else 0.0, dv)
        vy = _step_towards(vy0, ref.v_lateral if trot else 0.0, dv)
        self.yaw_rate_ref = _step_towards(
            self.yaw_rate_ref, self._yaw_rate_target(ref, trot), p.max_yaw_accel * dt
        )
        c, s = math.cos(yaw), math.sin(yaw)
        vwx, vwy = c * vx - s * vy, s * vx + c * vy
        # integrate, then keep on the leash around the measured position
        rx, ry, rz = self.p_ref.tolist()
        dx = rx + vwx * dt - px
        dy = ry + vwy * dt - py
        n = math.hypot(dx, dy)
        if n > p.max_pos_err:
            dx, dy = dx * p.max_pos_err / n, dy * p.max_pos_err / n
        z = _step_towards(rz, ref.height, p.max_height_rate * dt)
        yaw_ref = self.yaw_ref + self.yaw_rate_ref * dt
        self.yaw_ref = yaw + min(p.max_yaw_err, max(-p.max_yaw_err, yaw_ref - yaw))
        self.pitch_ref = _step_towards(self.pitch_ref, ref.pitch, p.max_pitch_rate * dt)
        self._ref_p_v[:] = ((px + dx, py + dy, z), (vwx, vwy, 0.0))
        self.v_ref_h[:] = (vx, vy)
        self.w_ref_w[2] = self.yaw_rate_ref

    def _yaw_rate_target(self, ref: BaseReference, trot: bool) -> float:
        """Commanded yaw rate; a heading target is tracked at a capped rate; none standing."""
        p = self.params
        if not trot:
            return 0.0
        if ref.heading is not None:
            err = wrap_angle(ref.heading - self.yaw_ref)
            return min(p.max_yaw_rate, max(-p.max_yaw_rate, p.heading_gain * err))
        return ref.yaw_rate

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
        hf, v = inp.hf, inp.v
        rot, r_yaw = hf.R_wb, hf.R_wh
        meas = self._meas  # rows: p, (unused), v, omega (world-aligned)
        np.copyto(meas[0], hf.p_wb)
        np.matmul(v[0:6].reshape(2, 3), rot.T, out=meas[2:4])  # R_wb [v_b, omega_b]
        err = self._err  # rows: e_p, e_r, e_v, e_w (world-aligned)
        np.subtract(self._ref, meas, out=err)
        np.matmul(rot_zy(self.yaw_ref, self.pitch_ref, self._rot_d), rot.T, out=self._rot_err)
        so3_log(self._rot_err, out=err[1])
        # eqs. 3-4 with diagonal gains in the yaw frame: rows e^T R_yaw = (R_yaw^T e)^T
        np.matmul(err, r_yaw, out=self._err_h)
        self._err_h *= self._gains
        np.add(self._err_h_k, self._err_h_d, out=self._pd_h)  # K e + D ė, linear / angular
        np.matmul(self._pd_h, r_yaw.T, out=self._wrench_2x3)
        dyn = inp.dyn
        self._add_feed_forward(rot, dyn.M[0:6, 6:], dyn.h[0:6], v[6:], dt)
        return self.wrench

    def _add_feed_forward(
        self, rot: FloatArray, m_bj: FloatArray, h_b: FloatArray, v_joints: FloatArray, dt: float
    ) -> None:
        """Whole-body coupling on the base (eq. 1, base rows): h_b + M_bj q̈_j, world-aligned."""
        if not self.params.coupling_comp:
            self.wrench[2] += self.mass * GRAVITY
            return
        ff = self._ff
        if self.params.accel_filter_hz > 0.0 and dt > 0.0:
            # first-order low-pass of the finite-difference joint accelerations
            alpha = min(1.0, 2.0 * math.pi * self.params.accel_filter_hz * dt)
            tmp = self._qdd_masked
            np.subtract(v_joints, self._v_prev, out=tmp)
            tmp *= alpha / dt
            self._qdd *= 1.0 - alpha
            self._qdd += tmp
            np.multiply(self._qdd, self.coupling_mask, out=tmp)
            np.matmul(m_bj, tmp, out=ff)
            ff += h_b
        else:
            np.copyto(ff, h_b)
        np.copyto(self._v_prev, v_joints)
        np.matmul(ff.reshape(2, 3), rot.T, out=self._ff_w)
        self._wrench_2x3 += self._ff_w
