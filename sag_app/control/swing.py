"""Swing-foot footholds and trajectories (world frame), for the four legs.

Foothold (Raibert heuristic with a capture-point correction), in the world, per leg::

    p_td = hip(t_td) + v T_st / 2 + (k_r + k_c sqrt(h / g)) (v - v_ref)

where ``hip(t_td)`` is the nominal foot position under the hip predicted at touchdown with the
reference velocity and yaw rate. It is computed at lift-off and re-planned every tick up to
``replan_until`` of the swing (so a push is answered by the step being taken), then frozen.

Trajectory from the lift-off point ``p0`` to the foothold ``p1`` with swing phase ``s`` in [0, 1]
and swing time ``T``: minimum-jerk blend ``b(s) = 10 s³ - 15 s⁴ + 6 s⁵`` in x, y, z plus a bump
``h_step (1 - cos 2 pi s) / 2`` in z; zero velocity at both ends::

    p = p0 + b(s) (p1 - p0) + e_z h_step (1 - cos 2 pi s) / 2
    v = ḃ (p1 - p0) + e_z h_step pi sin(2 pi s) / T,     ḃ = 30 s² (1 - s)² / T

Only the swinging legs are evaluated, in one compiled kernel (two legs of three coordinates: a
numpy call costs more than the arithmetic); a leg in stance reads ``p0`` and zero velocity.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.control.locomotion_params import SwingParams

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
GRAVITY = 9.81
_TWO_PI = 2.0 * math.pi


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
        self._pv = np.zeros((4, 2, 3))  # per leg: rows p_des, v_des
        self.p_des = self._pv[:, 0]
        self.v_des = self._pv[:, 1]
        self._start_z = self.p_start[:, 2]
        self._nominal = self.nominal_xy.copy()  # C-contiguous (4, 2), for the kernel
        self._swinging = np.zeros(4, dtype=bool)
        # the compiled step's constants: replan_until, step_height, touchdown_depth, k_raibert,
        # k_capture, max_step
        self._gains = np.array([params.replan_until, params.step_height, params.touchdown_depth,
                                params.k_raibert, params.k_capture, params.max_step])  # fmt: skip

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
            t_swing: swing duration [s].
            t_stance: stance duration [s].
        """
        flags = swinging.tolist()
        if True not in flags:  # stance legs do not read their trajectory
            return
        p = self.params
        replan_until = p.replan_until
        ox = oy = rvx = rvy = 0.0  # base xy + correction: only when a foothold is re-planned
        if any(f and s <= replan_until for f, s in zip(flags, swing_phase.tolist(), strict=True)):
            cx, cy = self._correction(p_base, v_w, v_ref_w, t_stance)
            bx, by = p_base[0:2].tolist()
            ox, oy = bx + cx, by + cy
            rvx, rvy = v_ref_w[0:2].tolist()
        _plan_kernel(
            swing_phase, swinging, self.p_start, self.p_target, self._nominal, ox, oy, yaw,
            rvx, rvy, yaw_rate_ref, t_swing, replan_until, p.step_height, p.touchdown_depth,
            self._pv,
        )  # fmt: skip

    def errors(
        self,
        stance: BoolArray,
        swing_phase: FloatArray,
        p_base: FloatArray,
        yaw: float,
        v_w: FloatArray,
        v_ref_w: FloatArray,
        yaw_rate_ref: float,
        t_swing: float,
        t_stance: float,
        p_feet: FloatArray,
        v_feet: FloatArray,
        p_err: FloatArray,
        v_err: FloatArray,
    ) -> None:
        """:meth:`plan` for the legs not in ``stance``, then the swing PD's errors ``p_err =
        p_des − p_feet`` and ``v_err = v_des − v_feet`` (4, 3) (left as they are when no leg
        swings), in one compiled call (:func:`_errors_kernel`)."""
        _errors_kernel(
            stance, swing_phase, p_base, yaw, v_w, v_ref_w, yaw_rate_ref, t_swing, t_stance,
            p_feet, v_feet, p_err, v_err, self._swinging, self.p_start, self.p_target,
            self._nominal, self._gains, self._pv,
        )  # fmt: skip

    def _correction(
        self, p_base: FloatArray, v_w: FloatArray, v_ref_w: FloatArray, t_stance: float
    ) -> tuple[float, float]:
        """Raibert ``v T_st / 2`` plus the (v - v_ref) feedback, clipped to ``max_step``, (x, y)
        [m]."""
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
        return cx, cy


@kernel
def _plan_kernel(
    phase: FloatArray, swinging: BoolArray, start: FloatArray, target: FloatArray,
    nominal: FloatArray, ox: float, oy: float, yaw: float, rvx: float, rvy: float,
    yaw_rate: float, t_swing: float, replan_until: float, h: float, depth: float,
    pv: FloatArray,
) -> None:  # fmt: skip
    """:meth:`SwingPlanner.plan`, compiled (numba): re-plan the footholds ``target`` (4, 3) of
    the swinging legs still before ``replan_until``, then write each leg's desired position and
    velocity into ``pv`` (4, 2, 3) (a stance leg: its lift-off point ``start`` at rest).

    The foothold ``p_td = (ox, oy) + Rz(yaw + yaw_rate t) nominal + v_ref t``, with ``t =
    (1 − s) T_sw`` the swing time left and ``(ox, oy)`` the base position plus the correction;
    its ``z`` is ``depth`` below lift-off. Scalar IEEE double arithmetic in the order written.
    """
    for leg in range(4):
        x0, y0, z0 = start[leg, 0], start[leg, 1], start[leg, 2]
        if not swinging[leg]:
            pv[leg, 0, 0], pv[leg, 0, 1], pv[leg, 0, 2] = x0, y0, z0
            pv[leg, 1, 0] = pv[leg, 1, 1] = pv[leg, 1, 2] = 0.0
            continue
        s = phase[leg]
        if s <= replan_until:
            t = (1.0 - s) * t_swing
            angle = yaw + yaw_rate * t
            c, sn = math.cos(angle), math.sin(angle)
            nx, ny = nominal[leg, 0], nominal[leg, 1]
            target[leg, 0] = ox + (c * nx - sn * ny) + rvx * t
            target[leg, 1] = oy + (sn * nx + c * ny) + rvy * t
            target[leg, 2] = z0 - depth
        dx, dy, dz = target[leg, 0] - x0, target[leg, 1] - y0, target[leg, 2] - z0
        s2 = s * s
        b = s2 * s * (10.0 + s * (6.0 * s - 15.0))  # 10 s³ - 15 s⁴ + 6 s⁵
        bd = 30.0 * s2 * (1.0 - s) * (1.0 - s) / t_swing
        angle = _TWO_PI * s
        bump = 0.5 * h * (1.0 - math.cos(angle))
        bump_d = h * math.pi * math.sin(angle) / t_swing
        pv[leg, 0, 0], pv[leg, 0, 1], pv[leg, 0, 2] = x0 + b * dx, y0 + b * dy, z0 + b * dz + bump
        pv[leg, 1, 0], pv[leg, 1, 1], pv[leg, 1, 2] = bd * dx, bd * dy, bd * dz + bump_d


@kernel
def _errors_kernel(
    stance: BoolArray, phase: FloatArray, p_base: FloatArray, yaw: float, v_w: FloatArray,
    v_ref_w: FloatArray, yaw_rate: float, t_swing: float, t_stance: float, p_feet: FloatArray,
    v_feet: FloatArray, p_err: FloatArray, v_err: FloatArray, swinging: BoolArray,
    start: FloatArray, target: FloatArray, nominal: FloatArray, gains: FloatArray,
    pv: FloatArray,
) -> None:  # fmt: skip
    """:meth:`SwingPlanner.errors`, compiled (numba): the swinging legs (not ``stance``) into
    ``swinging``; when one of them is still before ``replan_until``, the Raibert and capture-point
    correction of :meth:`SwingPlanner._correction` (``gains``: replan_until, step_height,
    touchdown_depth, k_raibert, k_capture, max_step); :func:`_plan_kernel`; then the errors.
    Scalar IEEE double arithmetic in the order the Python wrote."""
    any_swing, replan = False, False
    for leg in range(4):
        swinging[leg] = not stance[leg]
        if swinging[leg]:
            any_swing = True
            if phase[leg] <= gains[0]:
                replan = True
    if not any_swing:  # stance legs do not read their trajectory
        return
    ox = oy = rvx = rvy = 0.0  # base xy + correction: only when a foothold is re-planned
    if replan:
        z_sum = start[0, 2] + start[1, 2] + start[2, 2] + start[3, 2]
        height = max(0.05, p_base[2] - 0.25 * z_sum)
        k = gains[3] + gains[4] * math.sqrt(height / GRAVITY)
        vx, vy, rx, ry = v_w[0], v_w[1], v_ref_w[0], v_ref_w[1]
        half = 0.5 * t_stance
        cx, cy = vx * half + k * (vx - rx), vy * half + k * (vy - ry)
        n = math.hypot(cx, cy)
        max_step = gains[5]
        if n > max_step:
            cx, cy = cx * (max_step / n), cy * (max_step / n)
        ox, oy = p_base[0] + cx, p_base[1] + cy
        rvx, rvy = rx, ry
    _plan_kernel(phase, swinging, start, target, nominal, ox, oy, yaw, rvx, rvy, yaw_rate,
                 t_swing, gains[0], gains[1], gains[2], pv)  # fmt: skip
    for leg in range(4):
        for c in range(3):
            p_err[leg, c] = pv[leg, 0, c] - p_feet[leg, c]
            v_err[leg, c] = pv[leg, 1, c] - v_feet[leg, c]
