"""Swing-foot footholds and trajectories (world frame), for the four legs at once.

Foothold (Raibert heuristic with a capture-point correction), in the world, per leg::

    p_td = hip(t_td) + v T_st / 2 + (k_r + k_c sqrt(h / g)) (v - v_ref)

where ``hip(t_td)`` is the nominal foot position under the hip predicted at touchdown with the
reference velocity and yaw rate. It is computed at lift-off and re-planned every tick up to
``replan_until`` of the swing (so a push is answered by the step being taken), then frozen.

Trajectory from the lift-off point ``p0`` to the foothold ``p1`` with swing phase ``s`` in [0, 1]:
minimum-jerk blend ``b(s) = 10 s³ - 15 s⁴ + 6 s⁵`` in x, y, z plus a bump
``h_step (1 - cos 2 pi s) / 2`` in z; zero velocity at both ends. Position and velocity are
linear in the basis ``phi(s) = (s², s³, s⁴, s⁵, cos 2 pi s, sin 2 pi s, 1)``, so the four legs'
trajectories are two matrix products: ``[b, h bump, ḃ, h bump'] = phi(s) C`` (time derivatives,
``h = h_step``) and then, per leg, ``[p - p0; v] = [[b, h bump], [ḃ, h bump']] [p1 - p0; e_z]``.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from numpy.typing import NDArray

from sag_app.control.locomotion_params import SwingParams

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
GRAVITY = 9.81
_POWERS = np.array([2.0, 3.0, 4.0, 5.0])


def trajectory_coefficients(t_swing: float, step_height: float) -> FloatArray:
    """``C`` (7, 4): the basis ``phi(s)`` (module doc) → ``(b, h bump, ḃ, h bump')``.

    ``b = 10 s³ - 15 s⁴ + 6 s⁵``, ``ḃ = 30 (s² - 2 s³ + s⁴) / T``, ``h bump = h (1 - cos 2 pi s)
    / 2`` and ``h bump' = h pi sin(2 pi s) / T`` with ``T = t_swing`` [s], ``h = step_height`` [m].
    """
    c = np.zeros((7, 4))
    c[0:4, 0] = (0.0, 10.0, -15.0, 6.0)
    c[0:4, 2] = np.array([30.0, -60.0, 30.0, 0.0]) / t_swing
    c[4, 1], c[6, 1] = -0.5 * step_height, 0.5 * step_height
    c[5, 3] = step_height * math.pi / t_swing
    return c


class SwingPlanner:
    """Footholds and desired positions/velocities of swing feet.

    Attributes:
        p_start: (4, 3) lift-off positions, world [m].
        p_target: (4, 3) footholds, world [m].
        p_des, v_des: (4, 3) desired foot position [m] and velocity [m/s] of the last update.
    """

    def __init__(self, params: SwingParams, nominal_feet_b: FloatArray) -> None:
        """Args:
        params: step height, foothold gains, limits.
        nominal_feet_b: (4, 3) nominal foot positions in the base frame at home [m]; their
            x, y are the hip footprints, ``y`` widened by ``foot_y_offset`` outward.
        """
        self.params = params
        self.nominal_xy = np.array(nominal_feet_b[:, 0:2], dtype=np.float64)
        self.nominal_xy[:, 1] += np.sign(self.nominal_xy[:, 1]) * params.foot_y_offset
        self.p_start = np.zeros((4, 3))
        self.p_target = np.zeros((4, 3))
        self._pv = np.zeros((4, 2, 3))  # per leg: rows p_des - p_start (then p_des), v_des
        self.p_des = self._pv[:, 0]
        self.v_des = self._pv[:, 1]
        self._start_z = self.p_start[:, 2]
        self._hip = np.zeros((4, 3))
        self._hip_xy = self._hip[:, 0:2].view(np.complex128)[:, 0]  # x + i y, a view
        # the nominal hip footprints as complex numbers x + i y: rotating them all by their own
        # angle is then one product with exp(i angle)
        self._nominal_c = self.nominal_xy[:, 0] + 1j * self.nominal_xy[:, 1]
        self._rot_c = np.zeros(4, dtype=np.complex128)
        self._t_rem = np.zeros(4)
        self._basis = np.zeros((4, 7))
        self._basis[:, 6] = 1.0
        self._basis_cols = (self._basis[:, 0:4], self._basis[:, 4], self._basis[:, 5])
        self._blend = np.zeros((4, 2, 2))  # per leg [[b, h bump], [ḃ, h bump']]
        self._blend_4x4 = self._blend.reshape(4, 4)
        self._ends = np.zeros((4, 2, 3))  # per leg rows p_target - p_start, e_z
        self._ends[:, 1, 2] = 1.0
        self._delta = self._ends[:, 0]
        self._coeffs = np.zeros((7, 4))
        self._coeffs_for: tuple[float, float] | None = None

    def lift_off(self, legs: BoolArray, p_feet_w: FloatArray) -> None:
        """Record the lift-off point of the ``legs`` (4,) that start a swing."""
        self.p_start[legs] = p_feet_w[legs]

    def plan(
        self,
        swing_phase: FloatArray,
        swinging: BoolArray,
        p_base: FloatArray,
        yaw: float,
        v_w: FloatArray,
        v_ref_w: FloatArray,
        yaw_rate_ref: float,
        t_swing: float,
        t_stance: float,
    ) -> None:
        """Re-plan the footholds of the swinging legs and evaluate their trajectories.

        Args:
            swing_phase: (4,) swing progress in [0, 1].
            swinging: (4,) legs in swing.
            p_base: base position, world [m] (3,).
            yaw: measured yaw [rad].
            v_w: measured base velocity, world [m/s] (3,).
            v_ref_w: reference base velocity, world [m/s] (3,).
            yaw_rate_ref: reference yaw rate [rad/s].
            t_swing, t_stance: swing and stance durations [s].
        """
        p = self.params
        replan = swinging & (swing_phase <= p.replan_until)
        if True in replan.tolist():  # (a list test: ndarray.any's wrapper costs 10 times it)
            corr = self._correction(p_base, v_w, v_ref_w, t_stance)
            offset = complex(p_base[0], p_base[1]) + corr  # x + i y, common to all legs
            self._footholds(swing_phase, replan, offset, yaw, v_ref_w, yaw_rate_ref, t_swing)
        if True in swinging.tolist():  # stance legs do not read their trajectory
            self._trajectory(swing_phase, t_swing)

    def _footholds(
        self,
        s: FloatArray,
        legs: BoolArray,
        offset: complex,
        yaw: float,
        v_ref_w: FloatArray,
        yaw_rate: float,
        t_swing: float,
    ) -> None:
        """Footholds of the ``legs``: hip footprint predicted at touchdown plus ``offset``.

        In complex numbers ``x + i y``: ``p_td = offset + exp(i (yaw + yaw_rate t)) nominal +
        v_ref t`` with ``t = (1 - s) T_sw`` the swing time left (reference velocity and yaw
        rate) and ``offset`` the base position plus the correction (:meth:`_correction`).
        """
        t_rem = self._t_rem
        np.subtract(1.0, s, out=t_rem)
        t_rem *= t_swing
        rot = self._rot_c
        np.multiply(t_rem, 1j * yaw_rate, out=rot)
        np.exp(rot, out=rot)
        rot *= cmath.exp(1j * yaw)
        hip_xy = self._hip_xy
        np.multiply(rot, self._nominal_c, out=hip_xy)
        hip_xy += offset
        np.multiply(t_rem, complex(v_ref_w[0], v_ref_w[1]), out=rot)
        hip_xy += rot
        np.subtract(self._start_z, self.params.touchdown_depth, out=self._hip[:, 2])
        np.copyto(self.p_target, self._hip, where=legs[:, None])

    def _correction(
        self, p_base: FloatArray, v_w: FloatArray, v_ref_w: FloatArray, t_stance: float
    ) -> complex:
        """Raibert ``v T_st / 2`` plus the (v - v_ref) feedback, clipped to ``max_step``, as
        ``x + i y`` [m]."""
        p = self.params
        z0, z1, z2, z3 = self._start_z.tolist()
        height = max(0.05, float(p_base[2]) - 0.25 * (z0 + z1 + z2 + z3))
        k = p.k_raibert + p.k_capture * math.sqrt(height / GRAVITY)
        vx, vy = v_w[0:2].tolist()
        rx, ry = v_ref_w[0:2].tolist()
        half = 0.5 * t_stance
        cx, cy = vx * half + k * (vx - rx), vy * half + k * (vy - ry)
        n = math.hypot(cx, cy)
        if n > p.max_step:
            cx, cy = cx * (p.max_step / n), cy * (p.max_step / n)
        return complex(cx, cy)

    def _trajectory(self, s: FloatArray, t_swing: float) -> None:
        """Minimum-jerk blend in x, y, z plus the step-height bump in z (see module doc)."""
        h = self.params.step_height
        if self._coeffs_for != (t_swing, h):
            self._coeffs = trajectory_coefficients(t_swing, h)
            self._coeffs_for = (t_swing, h)
        powers, cos, sin = self._basis_cols
        np.power(s[:, None], _POWERS, out=powers)
        np.multiply(s, 2.0 * math.pi, out=cos)
        np.sin(cos, out=sin)
        np.cos(cos, out=cos)
        np.matmul(self._basis, self._coeffs, out=self._blend_4x4)
        np.subtract(self.p_target, self.p_start, out=self._delta)
        np.matmul(self._blend, self._ends, out=self._pv)
        self.p_des += self.p_start
