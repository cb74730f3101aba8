"""Per-tick rigid-body quantities of the robot from pinocchio (the 1 kHz hot path).

:meth:`RobotDynamics.update` runs the recursive algorithms once per tick
(``computeAllTerms`` + ``updateFramePlacements``); every accessor afterwards only reads results.
All quantities use pinocchio's conventions (see :mod:`sag_app.robot.model`): ``q`` (nq,) with
the base quaternion xyzw, ``v`` (nv,) with the base twist in the base frame. Jacobians and frame
velocities are ``LOCAL_WORLD_ALIGNED``: origin of the frame, axes of the world, linear rows first.

The floating-base equation of motion these terms belong to (paper eq. 1)::

    M(q) v_dot + h(q, v) = S^T tau + sum_i J_i(q)^T f_i,     h = C(q, v) v + g(q)
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sag_app.robot.model import RobotModel

__all__ = ["RobotDynamics"]

FloatArray = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotDynamics:
    """Mass matrix, bias forces, frame poses, Jacobians and velocities at one state.

    Arrays returned by the accessors are internal buffers, valid until the next
    :meth:`update`; copy them to keep them. Until the first update they hold the home pose at
    rest. Frames are pinocchio frame ids (see
    :class:`~sag_app.robot.index.RobotIndex`, ``frame_*``).

    Args:
        robot: the loaded robot (only its pinocchio model is used).
    """

    def __init__(self, robot: RobotModel) -> None:
        self.model: pin.Model = robot.pin
        self.data: pin.Data = self.model.createData()
        nv = self.model.nv
        self._m = np.zeros((nv, nv))
        self._lower = np.tril_indices(nv, -1)
        self._jacobians: dict[int, FloatArray] = {}
        self._stamp = 0
        self._jac_stamp: dict[int, int] = {}
        self._symmetrise = True
        self.update(robot.q_home, np.zeros(nv))  # results are always valid
        # some pinocchio versions fill only the upper triangle of M: detected once, here
        self._symmetrise = not np.array_equal(self.data.M, self.data.M.T)

    def update(self, q: FloatArray, v: FloatArray) -> None:
        """Compute every term at ``(q, v)`` once: M, h, g, joint Jacobians, frame placements.

        Args:
            q: configuration (nq,) [m, -, rad, m].
            v: generalised velocity (nv,) [m/s, rad/s].
        """
        pin.computeAllTerms(self.model, self.data, q, v)
        pin.updateFramePlacements(self.model, self.data)
        np.copyto(self._m, self.data.M)
        if self._symmetrise:
            self._m[self._lower] = self._m.T[self._lower]
        self._stamp += 1

    @property
    def M(self) -> FloatArray:  # noqa: N802 (the mass matrix is M in every textbook)
        """Joint-space mass matrix (nv, nv), symmetric, including rotor armature [kg, kg m²]."""
        return self._m

    @property
    def h(self) -> FloatArray:
        """Bias forces ``C(q, v) v + g(q)`` (nv,) [N, N m] (pinocchio ``nle``)."""
        return self.data.nle

    @property
    def g(self) -> FloatArray:
        """Generalised gravity ``g(q)`` (nv,) [N, N m]."""
        return self.data.g

    def frame_position(self, frame: int) -> FloatArray:
        """Origin of ``frame`` in the world (3,) [m]."""
        return self.data.oMf[frame].translation

    def frame_rotation(self, frame: int) -> FloatArray:
        """Orientation ``R_wf`` (3, 3) of ``frame`` in the world."""
        return self.data.oMf[frame].rotation

    def jacobian(self, frame: int) -> FloatArray:
        """Frame Jacobian (6, nv), LOCAL_WORLD_ALIGNED, linear rows first.

        ``[v_f; omega_f] = J v`` with ``v_f`` the world velocity of the frame origin [m/s] and
        ``omega_f`` its angular velocity in world axes [rad/s]. Computed once per update.
        """
        if self._jac_stamp.get(frame) != self._stamp:
            self._jacobians[frame] = pin.getFrameJacobian(self.model, self.data, frame, _LWA)
            self._jac_stamp[frame] = self._stamp
        return self._jacobians[frame]

    def frame_velocity(self, frame: int) -> FloatArray:
        """Twist of ``frame`` (6,), LOCAL_WORLD_ALIGNED: linear [m/s] then angular [rad/s]."""
        return pin.getFrameVelocity(self.model, self.data, frame, _LWA).vector
