"""Per-tick rigid-body quantities of the robot from pinocchio (the 1 kHz hot path).

:meth:`RobotDynamics.update` runs, once per tick, only the recursive algorithms whose results
the controller reads: ``crba`` in its WORLD convention (M, and the joint Jacobians in world axes
that ``computeJointJacobians`` would give: one pass instead of two), ``nonLinearEffects`` (h,
and the joint velocities that frame velocities need) and ``updateFramePlacements``.
``computeAllTerms`` would add the centroidal terms, the energies and ``g`` that no layer reads;
``g`` is computed on first access instead. The frame Jacobians are then read off ``data.J``
in compiled code (:func:`_lwa_kernel`), several frames in one call. Every accessor afterwards only
reads results: frame poses, M and h are views on pinocchio's buffers, made once.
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

from sag_app.compiled import kernel
from sag_app.robot.model import RobotModel

__all__ = ["RobotDynamics"]

FloatArray = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_WORLD = pin.Convention.WORLD  # crba's variant that also leaves the joint Jacobians in data.J
_ROOT_JOINT = 1  # pinocchio joint id of the free flyer (0 is the universe)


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
        self._jac_args: dict[int, tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]]
        self._jac_args = {}
        self._jac_stamp: dict[int, int] = {}
        self._stamp = 0
        self._g_stamp = -1
        self._q = np.array(robot.q_home, dtype=np.float64)
        self._symmetrise = True
        # views on pinocchio's own storage (written in place by every update)
        self._nle: FloatArray = self.data.nle
        self._poses: dict[int, tuple[FloatArray, FloatArray]] = {}
        self._position_sets: dict[tuple[int, ...], list[FloatArray]] = {}
        self._J: FloatArray = self.data.J  # the joint Jacobians (6, nv), world axes (a view)
        self._supports: dict[tuple[int, ...], tuple[NDArray[np.intp], NDArray[np.intp]]] = {}
        self._scratch: dict[tuple[int, ...], FloatArray] = {}  # positions of frame sets
        root = self.data.oMi[_ROOT_JOINT]
        self._base = (root.translation, root.rotation)
        self.update(robot.q_home, np.zeros(nv))  # results are always valid
        # pinocchio's Python crba fills the whole of M; some versions fill only the upper
        # triangle: detected once, here (then M is copied and mirrored every update)
        self._symmetrise = not np.array_equal(self.data.M, self.data.M.T)
        if not self._symmetrise:
            self._m = self.data.M

    def update(self, q: FloatArray, v: FloatArray) -> None:
        """Compute the read terms at ``(q, v)`` once: M, h, joint Jacobians, frame placements.

        Args:
            q: configuration (nq,) [m, -, rad, m].
            v: generalised velocity (nv,) [m/s, rad/s].
        """
        model, data = self.model, self.data
        pin.crba(model, data, q, _WORLD)  # M, and the joint Jacobians data.J on the way
        pin.nonLinearEffects(model, data, q, v)
        pin.updateFramePlacements(model, data)
        if self._symmetrise:
            np.copyto(self._m, data.M)
            self._m[self._lower] = self._m.T[self._lower]
        np.copyto(self._q, q)  # for g, on demand
        self._stamp += 1

    @property
    def M(self) -> FloatArray:  # noqa: N802 (the mass matrix is M in every textbook)
        """Joint-space mass matrix (nv, nv), symmetric, including rotor armature [kg, kg m²]."""
        return self._m

    @property
    def h(self) -> FloatArray:
        """Bias forces ``C(q, v) v + g(q)`` (nv,) [N, N m] (pinocchio ``nle``)."""
        return self._nle

    @property
    def g(self) -> FloatArray:
        """Generalised gravity ``g(q)`` (nv,) [N, N m], computed on the first access per update."""
        if self._g_stamp != self._stamp:
            pin.computeGeneralizedGravity(self.model, self.data, self._q)
            self._g_stamp = self._stamp
        return self.data.g

    @property
    def base_position(self) -> FloatArray:
        """Origin of the free-flyer (base) joint in the world ``p_wb`` (3,) [m]."""
        return self._base[0]

    @property
    def base_rotation(self) -> FloatArray:
        """Orientation ``R_wb`` (3, 3) of the free-flyer (base) joint in the world."""
        return self._base[1]

    def frame_position(self, frame: int) -> FloatArray:
        """Origin of ``frame`` in the world (3,) [m]."""
        return self._pose(frame)[0]

    def frame_rotation(self, frame: int) -> FloatArray:
        """Orientation ``R_wf`` (3, 3) of ``frame`` in the world."""
        return self._pose(frame)[1]

    def frame_positions(self, frames: tuple[int, ...], out: FloatArray) -> FloatArray:
        """Origins of several frames in the world, written into ``out`` (len(frames), 3) [m]."""
        views = self._position_sets.get(frames)
        if views is None:
            views = self._position_sets[frames] = [self._pose(f)[0] for f in frames]
        np.concatenate(views, out=out.reshape(-1))
        return out

    def _pose(self, frame: int) -> tuple[FloatArray, FloatArray]:
        """Views on the translation and rotation of ``oMf[frame]``, made on first use."""
        pose = self._poses.get(frame)
        if pose is None:
            placement = self.data.oMf[frame]
            pose = self._poses[frame] = (placement.translation, placement.rotation)
        return pose

    def jacobian(self, frame: int) -> FloatArray:
        """Frame Jacobian (6, nv), LOCAL_WORLD_ALIGNED, linear rows first.

        ``[v_f; omega_f] = J v`` with ``v_f`` the world velocity of the frame origin [m/s] and
        ``omega_f`` its angular velocity in world axes [rad/s]. Computed once per update.
        """
        if self._jac_stamp.get(frame) == self._stamp:
            return self._jacobians[frame]
        p, cols, counts, out = self.jacobian_inputs(frame)
        _lwa_kernel(self._J, p, cols, counts, 6, out)
        self._jac_stamp[frame] = self._stamp
        return out

    @property
    def joint_jacobians(self) -> FloatArray:
        """pinocchio's joint Jacobians ``data.J`` (6, nv): world axes, the velocity of the point
        at the world origin (what :func:`_lwa_kernel` reads the frame Jacobians from)."""
        return self._J

    def jacobian_inputs(
        self, frame: int
    ) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]:
        """What :func:`_lwa_kernel` reads for ``frame``, made once: a (1, 3) view on its
        position, its support columns and their count, and its Jacobian's buffer (6, nv)."""
        args = self._jac_args.get(frame)
        if args is None:
            out = self._jacobians[frame] = np.zeros((6, self.model.nv))
            p = self._pose(frame)[0].reshape(1, 3)
            args = self._jac_args[frame] = (p, *self._support((frame,)), out)
        return args

    def linear_jacobians(self, frames: tuple[int, ...], out: FloatArray) -> FloatArray:
        """The linear rows of several frame Jacobians, stacked into ``out`` (3 len(frames), nv).

        Same rows as :meth:`jacobian` (LOCAL_WORLD_ALIGNED), computed directly: for frames that
        only one layer reads (the feet), without the per-frame cache.
        """
        p = self._scratch.get(frames)
        if p is None:
            p = self._scratch[frames] = np.zeros((len(frames), 3))
        self.frame_positions(frames, p)
        cols, counts = self._support(frames)
        _lwa_kernel(self._J, p, cols, counts, 3, out)
        return out

    def linear_kinematics(
        self,
        frames: tuple[int, ...],
        v: FloatArray,
        p_out: FloatArray,
        J_out: FloatArray,
        v_out: FloatArray,
    ) -> None:
        """Positions ``p_out`` (k, 3) [m], linear Jacobian rows ``J_out`` (3 k, nv) (as
        :meth:`linear_jacobians`) and origin velocities ``v_out = J_out v`` (3 k,) [m/s] of k
        frames, in one compiled pass after the positions' gather."""
        self.frame_positions(frames, p_out)
        cols, counts = self._support(frames)
        _lwa_velocity_kernel(self._J, p_out, cols, counts, v, J_out, v_out)

    def _support(self, frames: tuple[int, ...]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """The velocity columns that move each frame (its parent joint's supporting joints),
        (k, nv) padded, and their counts (k,); made once per set of frames."""
        found = self._supports.get(frames)
        if found is None:
            model = self.model
            cols = np.zeros((len(frames), model.nv), dtype=np.intp)
            counts = np.zeros(len(frames), dtype=np.intp)
            for i, frame in enumerate(frames):
                support = model.supports[model.frames[frame].parentJoint]
                idx = [
                    model.joints[j].idx_v + k
                    for j in support
                    if j > 0
                    for k in range(model.joints[j].nv)
                ]
                cols[i, : len(idx)] = sorted(idx)
                counts[i] = len(idx)
            found = self._supports[frames] = (cols, counts)
        return found

    def frame_velocity(self, frame: int) -> FloatArray:
        """Twist of ``frame`` (6,), LOCAL_WORLD_ALIGNED: linear [m/s] then angular [rad/s]."""
        return pin.getFrameVelocity(self.model, self.data, frame, _LWA).vector


@kernel
def _lwa_kernel(
    J: FloatArray, p: FloatArray, cols: NDArray[np.intp], counts: NDArray[np.intp], rows: int,
    out: FloatArray,
) -> None:  # fmt: skip
    """LOCAL_WORLD_ALIGNED frame Jacobians of k frames at ``p`` (k, 3) [m] from the joint
    Jacobians ``J`` (6, nv) (pinocchio's ``data.J``: world axes, velocities of the point at the
    world origin): column ``c`` of a frame moved by joint column ``c`` is ``[J_lin + J_ang ×
    p; J_ang]``, zero elsewhere. ``rows`` 3 (linear rows only: ``out`` (3 k, nv)) or 6 (``out``
    (6 k, nv)). The same products and sums as ``pin.getFrameJacobian`` (compiled, numba)."""
    for i in range(p.shape[0]):
        r0 = rows * i
        for r in range(rows):
            for c in range(out.shape[1]):
                out[r0 + r, c] = 0.0
        px, py, pz = p[i, 0], p[i, 1], p[i, 2]
        for n in range(counts[i]):
            c = cols[i, n]
            wx, wy, wz = J[3, c], J[4, c], J[5, c]
            out[r0, c] = J[0, c] + (wy * pz - wz * py)
            out[r0 + 1, c] = J[1, c] + (wz * px - wx * pz)
            out[r0 + 2, c] = J[2, c] + (wx * py - wy * px)
            if rows == 6:
                out[r0 + 3, c], out[r0 + 4, c], out[r0 + 5, c] = wx, wy, wz


@kernel
def _lwa_velocity_kernel(
    J: FloatArray, p: FloatArray, cols: NDArray[np.intp], counts: NDArray[np.intp],
    v: FloatArray, out: FloatArray, vel: FloatArray,
) -> None:  # fmt: skip
    """:func:`_lwa_kernel`'s linear rows into ``out`` (3 k, nv), and ``vel = out v`` (3 k,)
    summed over the columns in order (compiled, numba)."""
    _lwa_kernel(J, p, cols, counts, 3, out)
    for r in range(out.shape[0]):
        total = 0.0
        for c in range(out.shape[1]):
            total += out[r, c] * v[c]
        vel[r] = total
