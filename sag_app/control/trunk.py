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


def rot_zy(yaw: float, pitch: float) -> FloatArray:
    """``rot_z(yaw) @ rot_y(pitch)`` (3, 3) in closed form."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    return np.array([[cy * cp, -sy, cy * sp], [sy * cp, cy, sy * sp], [-sp, 0.0, cp]])


def yaw_of(rot: FloatArray) -> float:
    """Heading of the body x axis projected on the ground plane [rad]."""
    return math.atan2(rot[1, 0], rot[0, 0])


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def so3_log(rot: FloatArray) -> FloatArray:
    """Rotation vector (3,) of a rotation matrix: ``exp([w]x) = rot``, ``|w| <= pi``.

    Uses the antisymmetric part away from pi and the symmetric part near pi.
    """
    cos_t = min(1.0, max(-1.0, 0.5 * (rot[0, 0] + rot[1, 1] + rot[2, 2] - 1.0)))
    vee = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    theta = math.acos(cos_t)
    if theta < 1e-6:
        return 0.5 * vee
    if theta < math.pi - 1e-3:
        return vee * (0.5 * theta / math.sin(theta))
    # near pi: sym(rot) = cos(t) I + (1 - cos(t)) a a^T; its largest diagonal entry gives the
    # best-conditioned column a a_k; the sign comes from vee = 2 sin(t) a
    sym = 0.5 * (rot + rot.T)
    k = int(np.argmax(np.diag(sym)))
    axis = sym[:, k] - cos_t * np.eye(3)[k]
    axis /= np.linalg.norm(axis)
    if axis @ vee < 0.0:
        axis = -axis
    return theta * axis


def _step_towards(value: float, target: float, max_step: float) -> float:
    return value + min(max_step, max(-max_step, target - value))


class TrunkController:
    """Base references (integrated, rate-limited, leashed) and the desired wrench (eqs. 3-4).

    Attributes:
        p_ref: (3,) base position reference in the world [m].
        yaw_ref: yaw reference [rad] (unwrapped).
        v_ref_h: (2,) forward/lateral velocity reference after the rate limit [m/s].
        yaw_rate_ref: yaw rate reference [rad/s].
        pitch_ref: pitch reference [rad].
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
        self.p_ref = np.zeros(3)
        self.yaw_ref = 0.0
        self.v_ref_h = np.zeros(2)
        self.yaw_rate_ref = 0.0
        self.pitch_ref = 0.0
        self.wrench = np.zeros(6)
        self._initialised = False
        self.v_ref_w = np.zeros(3)
        self.w_ref_w = np.zeros(3)
        self._gains = np.array([params.kp_lin, params.kd_lin, params.kp_rot, params.kd_rot])
        self._err = np.zeros((4, 3))
        self._err_h = np.zeros((4, 3))
        self._pd_h = np.zeros((2, 3))
        self._qdd = np.zeros(n_joints)
        #: (nv - 6,) 1 for the joints whose acceleration enters M_bj q̈_j (arm, swing legs);
        #: stance legs move with the base through the closed chain and are left out
        self.coupling_mask = np.ones(n_joints)
        self._qdd_masked = np.zeros(n_joints)
        self._ff = np.zeros(6)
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
        does not wind them up.
        """
        p = self.params
        px, py = float(p_base[0]), float(p_base[1])
        if not self._initialised:
            self.reset(p_base, yaw, float(p_base[2]), 0.0)
        trot = ref.gait is GaitMode.TROT
        dv = p.max_accel * dt
        vx = _step_towards(float(self.v_ref_h[0]), ref.v_forward if trot else 0.0, dv)
        vy = _step_towards(float(self.v_ref_h[1]), ref.v_lateral if trot else 0.0, dv)
        self.yaw_rate_ref = _step_towards(
            self.yaw_rate_ref, self._yaw_rate_target(ref, trot), p.max_yaw_accel * dt
        )
        c, s = math.cos(yaw), math.sin(yaw)
        vwx, vwy = c * vx - s * vy, s * vx + c * vy
        # integrate, then keep on the leash around the measured position
        dx = float(self.p_ref[0]) + vwx * dt - px
        dy = float(self.p_ref[1]) + vwy * dt - py
        n = math.hypot(dx, dy)
        if n > p.max_pos_err:
            dx, dy = dx * p.max_pos_err / n, dy * p.max_pos_err / n
        z = _step_towards(float(self.p_ref[2]), ref.height, p.max_height_rate * dt)
        yaw_ref = self.yaw_ref + self.yaw_rate_ref * dt
        self.yaw_ref = yaw + min(p.max_yaw_err, max(-p.max_yaw_err, yaw_ref - yaw))
        self.pitch_ref = _step_towards(self.pitch_ref, ref.pitch, p.max_pitch_rate * dt)
        self.p_ref[:] = (px + dx, py + dy, z)
        self.v_ref_h[:] = (vx, vy)
        self.v_ref_w[:] = (vwx, vwy, 0.0)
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

    def compute_wrench(
        self,
        rot: FloatArray,
        p_base: FloatArray,
        v_w: FloatArray,
        omega_w: FloatArray,
        m_bj: FloatArray,
        h_b: FloatArray,
        v_joints: FloatArray,
        dt: float,
    ) -> FloatArray:
        """Desired wrench W_b^d (6,) about the base origin, world-aligned (eqs. 3-4 + eq. 1).

        Args:
            rot: base rotation R_wb (3, 3).
            p_base: base position in the world [m] (3,).
            v_w, omega_w: base linear [m/s] and angular [rad/s] velocity, world-aligned (3,).
            m_bj: base rows of the mass matrix against the joints M_b[lj] (6, nv - 6), pinocchio
                base-local convention.
            h_b: base rows of the nonlinear effects h (6,), base-local.
            v_joints: joint rates (nv - 6,) [rad/s].
            dt: time since the last call [s].

        Returns:
            The wrench (owned by the controller, overwritten next call).
        """
        r_yaw = rot_z(yaw_of(rot))
        rot_d = rot_zy(self.yaw_ref, self.pitch_ref)
        err = self._err  # rows: e_p, e_v, e_r, e_w (world-aligned)
        np.subtract(self.p_ref, p_base, out=err[0])
        np.subtract(self.v_ref_w, v_w, out=err[1])
        err[2] = so3_log(rot_d @ rot.T)
        np.subtract(self.w_ref_w, omega_w, out=err[3])
        # eqs. 3-4 with diagonal gains in the yaw frame: rows e^T R_yaw = (R_yaw^T e)^T
        np.matmul(err, r_yaw, out=self._err_h)
        self._err_h *= self._gains
        self._pd_h[0] = self._err_h[0] + self._err_h[1]
        self._pd_h[1] = self._err_h[2] + self._err_h[3]
        np.matmul(self._pd_h, r_yaw.T, out=self._wrench_2x3)
        self._add_feed_forward(rot, m_bj, h_b, v_joints, dt)
        return self.wrench

    def _add_feed_forward(
        self, rot: FloatArray, m_bj: FloatArray, h_b: FloatArray, v_joints: FloatArray, dt: float
    ) -> None:
        """Whole-body coupling on the base (eq. 1, base rows): h_b + M_bj q̈_j, world-aligned."""
        if not self.params.coupling_comp:
            self.wrench[2] += self.mass * GRAVITY
            return
        ff = self._ff
        ff[:] = h_b
        if self.params.accel_filter_hz > 0.0 and dt > 0.0:
            # first-order low-pass of the finite-difference joint accelerations
            alpha = min(1.0, 2.0 * math.pi * self.params.accel_filter_hz * dt)
            tmp = self._qdd_masked
            np.subtract(v_joints, self._v_prev, out=tmp)
            tmp *= alpha / dt
            self._qdd *= 1.0 - alpha
            self._qdd += tmp
            np.multiply(self._qdd, self.coupling_mask, out=tmp)
            ff += m_bj @ tmp
        np.copyto(self._v_prev, v_joints)
        self._wrench_2x3 += ff.reshape(2, 3) @ rot.T
