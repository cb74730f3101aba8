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
        self._neg_tau_max = -self._tau_max
        self.f_foot = np.zeros((4, 3))
        self._unclipped = np.zeros((4, 3))
        self._tmp = np.zeros((4, 3))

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
        f = self.f_foot
        all_stance = False not in stance.tolist()  # standing, double support: no swing PD
        st = stance[:, None]
        if all_stance:
            np.negative(f_ground, out=f)
        else:
            np.multiply(self._kp, p_err, out=f)
            np.multiply(self._kd, v_err, out=self._tmp)
            f += self._tmp  # swing PD force
            np.negative(f_ground, out=f, where=st)
        # tau = J^T f for each leg: (4, 3, 3)^T @ (4, 3, 1)
        np.matmul(f[:, None, :], j_legs, out=out[:, None, :])
        if self.params.gravity_comp:
            out += h_legs
        if self.params.kd_stance > 0.0:
            np.multiply(qd_legs, self.params.kd_stance, out=self._tmp)
            if all_stance:
                out -= self._tmp
            else:
                np.subtract(out, self._tmp, out=out, where=st)
        np.copyto(self._unclipped, out)  # for :attr:`saturated`, on demand
        np.minimum(out, self._tau_max, out=out)  # (np.clip costs twice this)
        np.maximum(out, self._neg_tau_max, out=out)
        return out
