"""Swing-foot footholds and trajectories (world frame), for the four legs at once.

Foothold (Raibert heuristic with a capture-point correction), in the world, per leg::

    p_td = hip(t_td) + v T_st / 2 + (k_r + k_c sqrt(h / g)) (v - v_ref)

where ``hip(t_td)`` is the nominal foot position under the hip predicted at touchdown with the
reference velocity and yaw rate. It is computed at lift-off and re-planned every tick up to
``replan_until`` of the swing (so a push is answered by the step being taken), then frozen.

Trajectory from the lift-off point ``p0`` to the foothold ``p1`` with swing phase ``s`` in [0, 1]:
minimum-jerk blend ``b(s) = 10 s³ - 15 s⁴ + 6 s⁵`` in x, y, z plus a bump
``h_step (1 - cos 2 pi s) / 2`` in z; zero velocity at both ends.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sag_app.control.locomotion_params import SwingParams

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
GRAVITY = 9.81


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
        self.p_des = np.zeros((4, 3))
        self.v_des = np.zeros((4, 3))
        self._hip = np.zeros((4, 3))
        self._corr = np.zeros(2)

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
        if replan.any():
            self._footholds(swing_phase, replan, p_base, yaw, v_w, v_ref_w, yaw_rate_ref, t_swing)
            self._add_correction(replan, p_base, v_w, v_ref_w, t_stance)
        self._trajectory(swing_phase, t_swing)

    def _footholds(
        self,
        s: FloatArray,
        legs: BoolArray,
        p_base: FloatArray,
        yaw: float,
        v_w: FloatArray,
        v_ref_w: FloatArray,
        yaw_rate: float,
        t_swing: float,
    ) -> None:
        """Hip footprint predicted at touchdown (reference velocity and yaw rate), per leg."""
        t_rem = (1.0 - s) * t_swing
        ang = yaw + yaw_rate * t_rem
        c, sn = np.cos(ang), np.sin(ang)
        x, y = self.nominal_xy[:, 0], self.nominal_xy[:, 1]
        hip = self._hip
        hip[:, 0] = p_base[0] + c * x - sn * y + v_ref_w[0] * t_rem
        hip[:, 1] = p_base[1] + sn * x + c * y + v_ref_w[1] * t_rem
        hip[:, 2] = self.p_start[:, 2] - self.params.touchdown_depth
        np.copyto(self.p_target, hip, where=legs[:, None])

    def _add_correction(
        self,
        legs: BoolArray,
        p_base: FloatArray,
        v_w: FloatArray,
        v_ref_w: FloatArray,
        t_stance: float,
    ) -> None:
        """Raibert ``v T_st / 2`` plus the (v - v_ref) feedback, clipped to ``max_step``."""
        p = self.params
        st = self.p_start
        height = max(0.05, p_base[2] - 0.25 * (st[0, 2] + st[1, 2] + st[2, 2] + st[3, 2]))
        k = p.k_raibert + p.k_capture * math.sqrt(height / GRAVITY)
        self._corr[:] = v_w[0:2] * (0.5 * t_stance) + k * (v_w[0:2] - v_ref_w[0:2])
        n = math.hypot(self._corr[0], self._corr[1])
        if n > p.max_step:
            self._corr *= p.max_step / n
        np.add(self.p_target[:, 0:2], self._corr, out=self.p_target[:, 0:2], where=legs[:, None])

    def _trajectory(self, s: FloatArray, t_swing: float) -> None:
        """Minimum-jerk blend in x, y, z plus the step-height bump in z (see module doc)."""
        s2 = s * s
        b = s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
        db = 30.0 * s2 * (1.0 - 2.0 * s + s2) / t_swing
        d = self.p_target - self.p_start
        np.multiply(d, b[:, None], out=self.p_des)
        self.p_des += self.p_start
        np.multiply(d, db[:, None], out=self.v_des)
        two_pi_s = 2.0 * math.pi * s
        self.p_des[:, 2] += self.params.step_height * 0.5 * (1.0 - np.cos(two_pi_s))
        self.v_des[:, 2] += self.params.step_height * math.pi * np.sin(two_pi_s) / t_swing
