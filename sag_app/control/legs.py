"""Leg torques (paper eq. 5): stance feed-forward from the QP forces plus swing PD.

    tau_l = h_l - J_lᵀ F_g                                   (stance; eq. 5 feed-forward + eq. 1)
    tau_l = h_l + J_lᵀ (K_p (p_d - p) + K_d (v_d - v))        (swing; the PD of eq. 5)

``J_l`` (3, 3) is the linear, world-aligned foot Jacobian restricted to the leg's own joints.
The swing PD is written in Cartesian space and mapped by ``J_lᵀ`` rather than as a joint PD on an
inverse-kinematics solution: the stiffness is then isotropic at the foot whatever the knee
angle, no IK (and none of its branch or reach problems) is needed at 1 kHz, and the same
Jacobian already serves the stance term. ``h_l`` (the leg rows of the bias forces) compensates
the weight of the legs. The result is clipped to the HAA/HFE/KFE torque limits.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.control.locomotion_params import LegParams

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class LegController:
    """Batched eq. 5 for the four legs.

    Attributes:
        f_foot: (4, 3) force each foot applies, world-aligned [N], of the last call:
            ``-F_g`` in stance, the swing PD force in swing.
        saturated: (4, 3) joints clipped at their torque limit in the last call (computed
            on access from the unclipped torques, which :meth:`compute` keeps).
    """

    def __init__(self, params: LegParams) -> None:
        """Args:
        params: swing gains, stance damping, torque limits.
        """
        self.params = params
        self._kp = np.array(params.kp_swing)
        self._kd = np.array(params.kd_swing)
        self._tau_max = np.array(params.tau_max)
        self.f_foot = np.zeros((4, 3))
        self._unclipped = np.zeros((4, 3))

    @property
    def gains(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(kp_swing, kd_swing, tau_max)`` (3,) each, as the compiled law reads them."""
        return self._kp, self._kd, self._tau_max

    @property
    def unclipped(self) -> FloatArray:
        """(4, 3) torques of the last call before clipping [N m] (a buffer the law writes)."""
        return self._unclipped

    @property
    def saturated(self) -> BoolArray:
        """(4, 3) joints whose torque exceeded the limit (and was clipped) in the last call."""
        out: BoolArray = np.abs(self._unclipped) > self._tau_max
        return out

    def compute(
        self,
        j_legs: FloatArray,
        f_ground: FloatArray,
        stance: BoolArray,
        p_err: FloatArray,
        v_err: FloatArray,
        h_legs: FloatArray,
        qd_legs: FloatArray,
        out: FloatArray,
    ) -> FloatArray:
        """Joint torques of the legs.

        Args:
            j_legs: (4, 3, 3) foot Jacobians, linear world-aligned rows, leg joint columns.
            f_ground: (4, 3) ground reaction forces from the QP (eq. 2) [N].
            stance: (4,) legs in stance.
            p_err: (4, 3) swing position error p_d - p, world-aligned [m].
            v_err: (4, 3) swing velocity error v_d - v, world-aligned [m/s].
            h_legs: (4, 3) leg rows of h [N m].
            qd_legs: (4, 3) joint rates [rad/s].
            out: (4, 3) array to write the torques into [N m] (HAA, HFE, KFE per leg).

        Returns:
            ``out``.
        """
        p = self.params
        _eq5_kernel(j_legs, f_ground, stance, p_err, v_err, self._kp, self._kd, h_legs, qd_legs,
                    p.gravity_comp, p.kd_stance, self._tau_max, self.f_foot, self._unclipped,
                    out)  # fmt: skip
        return out


@kernel
def _eq5_kernel(
    j_legs: FloatArray, f_ground: FloatArray, stance: BoolArray, p_err: FloatArray,
    v_err: FloatArray, kp: FloatArray, kd: FloatArray, h_legs: FloatArray, qd_legs: FloatArray,
    gravity_comp: bool, kd_stance: float, tau_max: FloatArray, f: FloatArray,
    unclipped: FloatArray, tau: FloatArray,
) -> None:  # fmt: skip
    """:meth:`LegController.compute` in one compiled pass (numba): the foot forces
    (:func:`_foot_forces_kernel`), ``tau = J_lᵀ f`` per leg (the three products summed in
    row order), then :func:`_finish_kernel`."""
    _foot_forces_kernel(f_ground, stance, p_err, v_err, kp, kd, f)
    for i in range(4):
        f0, f1, f2 = f[i, 0], f[i, 1], f[i, 2]
        for c in range(3):
            tau[i, c] = f0 * j_legs[i, 0, c] + f1 * j_legs[i, 1, c] + f2 * j_legs[i, 2, c]
    _finish_kernel(tau, stance, h_legs, qd_legs, gravity_comp, kd_stance, tau_max, unclipped)


@kernel
def _foot_forces_kernel(
    f_ground: FloatArray, stance: BoolArray, p_err: FloatArray, v_err: FloatArray,
    kp: FloatArray, kd: FloatArray, f: FloatArray,
) -> None:  # fmt: skip
    """The force each foot applies (4, 3) into ``f``: ``−F_g`` in stance, the swing PD
    ``K_p e_p + K_d e_v`` in swing (compiled, numba; elementwise, bit-identical to numpy's)."""
    for i in range(4):
        for c in range(3):
            if stance[i]:
                f[i, c] = -f_ground[i, c]
            else:
                f[i, c] = kp[c] * p_err[i, c] + kd[c] * v_err[i, c]


@kernel
def _finish_kernel(
    tau: FloatArray, stance: BoolArray, h_legs: FloatArray, qd_legs: FloatArray,
    gravity_comp: bool, kd_stance: float, tau_max: FloatArray, unclipped: FloatArray,
) -> None:  # fmt: skip
    """``tau`` (4, 3) ``+= h_l`` (with ``gravity_comp``), ``−= k_d,st q̇`` on stance legs, kept
    unclipped in ``unclipped``, then clipped to ``±tau_max`` (compiled, numba; elementwise)."""
    for i in range(4):
        for c in range(3):
            t = tau[i, c]
            if gravity_comp:
                t += h_legs[i, c]
            if kd_stance > 0.0 and stance[i]:
                t -= qd_legs[i, c] * kd_stance
            unclipped[i, c] = t
            t = min(t, tau_max[c])
            tau[i, c] = max(t, -tau_max[c])
