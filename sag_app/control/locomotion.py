"""Locomotion controller: gait schedule → trunk wrench → ground forces → leg torques.

One call per 1 kHz tick (paper Sec. II-B, II-C)::

    stance/swing  ← gait schedule (+ early touchdown from contacts)
    W_b^d         ← trunk PD (eqs. 3-4) + h_b + M_bj q̈_j feed-forward (eq. 1)
    F_g           ← QP (eq. 2) over the stance feet
    tau_l         ← -J_lᵀ F_g + swing PD + h_l (eq. 5), clipped

The caller owns the clock and the model update: :meth:`LocomotionController.compute` takes the
tick's :class:`~sag_app.control.inputs.ControlInput`, whose dynamics and Horizontal Frame are
already updated at ``(state.q, state.v)``; the base pose and the one yaw of the tick come from
that Horizontal Frame. Every buffer is allocated in the constructor.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.control.force_qp import ForceQP, _unconstrained_kernel
from sag_app.control.gait import GaitSchedule
from sag_app.control.inputs import ControlInput
from sag_app.control.legs import LegController, _eq5_kernel
from sag_app.control.locomotion_params import LocomotionParams
from sag_app.control.references import BaseReference, GaitMode
from sag_app.control.swing import SwingPlanner
from sag_app.control.torque_monitor import TorqueMonitor
from sag_app.control.trunk import TrunkController
from sag_app.errors import ModelError
from sag_app.robot import names
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel

FloatArray = NDArray[np.float64]


def nominal_feet_base(robot: RobotModel) -> FloatArray:
    """Foot positions (4, 3) in the base frame at the home configuration [m]."""
    data = robot.pin.createData()
    pin.framesForwardKinematics(robot.pin, data, robot.q_home)
    base = data.oMf[_trunk_frame(robot)]
    feet = [data.oMf[int(f)].translation for f in robot.index.frame_feet]
    return np.array([base.rotation.T @ (p - base.translation) for p in feet])


def _torque_monitor(robot: RobotModel, params: LocomotionParams) -> TorqueMonitor:
    """The leg joints' command entries, sensor entries and names, in leg-major order."""
    sensor = np.asarray(robot.index.leg_v).ravel() - 6
    joint_names = tuple(_joint_at(robot, int(k)) for k in sensor)
    cmd = np.asarray(names.CMD_LEGS, dtype=np.intp).ravel()
    act = np.asarray(robot.index.leg_act, dtype=np.intp).ravel()  # the same order as CMD_LEGS
    limit = np.abs(robot.mj.actuator_ctrlrange[act]).max(axis=1)
    return TorqueMonitor(params.monitor, cmd, sensor.astype(np.intp), joint_names, limit)


def _joint_at(robot: RobotModel, k: int) -> str:
    """Name of the joint whose velocity is ``v[6 + k]``."""
    model = robot.pin
    joints = range(2, model.njoints)
    return next(model.names[j] for j in joints if model.joints[j].idx_v == 6 + k)


def _trunk_frame(robot: RobotModel) -> int:
    if not robot.pin.existFrame(names.TRUNK_BODY):
        raise ModelError(f"pinocchio model has no frame named {names.TRUNK_BODY!r}")
    return int(robot.pin.getFrameId(names.TRUNK_BODY))


def _trunk_mask_legs(trunk: TrunkController, leg_j: NDArray[np.intp]) -> FloatArray:
    """The (4, 3) leg entries of ``trunk.coupling_mask`` as a writable view.

    Raises:
        ModelError: the leg joints are not one contiguous run of the joints (no view exists).
    """
    rows = _rows_of(leg_j)
    if not isinstance(rows, slice):
        raise ModelError(f"leg joints {leg_j.ravel().tolist()} are not contiguous")
    view: FloatArray = trunk.coupling_mask[rows].reshape(4, 3)
    return view


def _leg_blocks_view(j_feet: FloatArray, leg_v: NDArray[np.intp]) -> FloatArray | None:
    """``j_feet[3 i + r, leg_v[i, c]]`` (4, 3, 3) as a strided view of ``j_feet`` (12, nv), or
    None when leg i's columns are not ``c0 + 3 i + c`` (then no such view exists)."""
    c0 = int(leg_v[0, 0])
    if not np.array_equal(leg_v, c0 + np.arange(12).reshape(4, 3)):
        return None
    row, col = j_feet.strides
    view: FloatArray = np.lib.stride_tricks.as_strided(
        j_feet[:, c0:], shape=(4, 3, 3), strides=(3 * row + 3 * col, row, col), writeable=False
    )
    return view


def _rows_of(index: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    """``index`` (4, 3) as a slice when it is one contiguous run (a view, no gather), else flat."""
    flat = index.ravel()
    if np.array_equal(flat, np.arange(flat[0], flat[0] + flat.size)):
        return slice(int(flat[0]), int(flat[0]) + flat.size)
    return flat


class LocomotionController:
    """Leg torques (4, 3) from the measured state and the base reference.

    Attributes:
        gait: the stance/swing schedule.
        trunk: base references and desired wrench.
        qp: the ground-force QP (its ``failures`` counter feeds the metrics).
        swing: footholds and swing trajectories.
        legs: the eq. 5 torque law.
        stance: (4,) legs treated as stance in the last tick.
        f_ground: (4, 3) ground reaction forces of the last tick, world-aligned [N].
        p_feet: (4, 3) measured foot positions, world [m].
    """

    def __init__(self, robot: RobotModel, params: LocomotionParams) -> None:
        """Args:
        robot: the loaded robot model (indices, mass, home pose).
        params: all locomotion gains and limits.
        """
        self.robot = robot
        self.params = params
        n_joints = robot.pin.nv - 6
        self.gait = GaitSchedule(params.gait)
        self.trunk = TrunkController(params.trunk, robot.mass, n_joints)
        self.qp = ForceQP(params.qp)
        self.swing = SwingPlanner(params.swing, nominal_feet_base(robot))
        self.legs = LegController(params.legs)
        self.monitor = _torque_monitor(robot, params)
        self._stop: BaseReference | None = None
        self._feet = tuple(int(f) for f in robot.index.frame_feet)
        self._leg_v = np.asarray(robot.index.leg_v)
        self._leg_rows = _rows_of(self._leg_v)
        # the coupling mask's leg entries (leg columns among the joints), as a (4, 3) view
        self._mask_legs = _trunk_mask_legs(self.trunk, self._leg_v - 6)
        self.stance = np.ones(4, dtype=bool)
        self.f_ground = np.zeros((4, 3))
        self.p_feet = np.zeros((4, 3))
        self._v_feet = np.zeros((4, 3))
        self._v_feet_flat = self._v_feet.reshape(12)
        self._j_feet = np.zeros((12, robot.pin.nv))
        # (4, 3, 3) blocks: rows of leg i, columns of leg i's joints; a strided view on _j_feet
        # when leg i's joints are columns c0 + 3 i .. c0 + 3 i + 2 (no gather per tick)
        view = _leg_blocks_view(self._j_feet, self._leg_v)
        self._j_legs_flat: FloatArray | None = None
        if view is None:
            view = np.zeros((4, 3, 3))
            self._j_legs_flat = view.reshape(36)
        self._j_legs: FloatArray = view
        rows = np.arange(12).reshape(4, 3, 1)
        cols = self._leg_v[:, None, :]
        self._leg_block = (rows * robot.pin.nv + cols).ravel()  # flat indices into _j_feet
        self._started = False
        self._p_rel = np.zeros((4, 3))
        self._p_err = np.zeros((4, 3))
        self._v_err = np.zeros((4, 3))
        self._tau = np.zeros((4, 3))
        self._t_prev: float | None = None
        self._mask_for: tuple[bool, ...] | None = None  # the stance set the mask was set for
        self._h_of: RobotDynamics | None = None
        self._h_legs = np.zeros((4, 3))
        self._leg_v_flat = self._leg_v.astype(np.intp).ravel()
        self._gather = np.zeros((2, 4, 3))  # the closed-form pass's h_l and q̇_l
        # _closed_form_kernel's arguments that stay the same objects from tick to tick
        qp, legs, lp = self.qp, self.legs, params.legs
        kp, kd, tau_max = legs.gains
        self._closed_form = (
            self.p_feet, self.stance, qp.regularisation, qp.params.mu, qp.params.f_min,
            qp.params.f_max, qp.forces, self.f_ground, self._p_rel, self._j_legs, self._p_err,
            self._v_err, kp, kd, self._leg_v_flat, lp.gravity_comp, lp.kd_stance, tau_max,
            legs.f_foot, legs.unclipped, self._gather,
        )  # fmt: skip

    @property
    def metrics(self) -> dict[str, Any]:
        """Counters for ``metrics.json``; ``gait_stopped``: the motor that stopped the gait."""
        tripped = self.monitor.tripped
        stopped = None if tripped is None else {"joint": tripped[0], "t_s": tripped[1]}
        return {"qp_failures": self.qp.failures, "qp_cold_retries": self.qp.cold_retries,
                "gait_stopped": stopped}  # fmt: skip

    def _stop_reference(self, ref: BaseReference) -> BaseReference:
        """A stand where the base is, lowered, once a leg motor fell short (latched)."""
        if self._stop is None:
            lowered = ref.height - self.params.monitor.lower_m
            self._stop = dataclasses.replace(
                ref, gait=GaitMode.STAND, v_forward=0.0, v_lateral=0.0, yaw_rate=0.0,
                heading=None, height=lowered, pitch=0.0,
            )  # fmt: skip
        return self._stop

    def compute(
        self, inp: ControlInput, ref: BaseReference, out: FloatArray | None = None
    ) -> FloatArray:
        """Leg torques for this tick.

        Args:
            inp: this tick's state, dynamics and Horizontal Frame (all updated).
            ref: the base reference.
            out: optional (4, 3) array for the torques; else an internal buffer.

        Returns:
            (4, 3) joint torques [N m], legs FL, FR, RL, RR x (HAA, HFE, KFE).
        """
        dt = self._advance_clock(inp.t)
        if self.monitor.update(inp.state):
            ref = self._stop_reference(ref)
        v, hf = inp.v, inp.hf
        self.gait.update(dt, ref.gait)
        gait = self.gait
        gait.stance_with_contact(inp.state.foot_contact, self.stance)
        flags = gait.contact_stance
        self._read_feet(inp.dyn, v)
        if gait.any_lift_off:
            self.swing.lift_off(gait.lift_off, self.p_feet)
        if flags != self._mask_for:  # swing legs are coupled (the mask changes with the set)
            np.logical_not(self.stance[:, None], out=self._mask_legs)
            self._mask_for = flags
        wrench = self.trunk.step(ref, inp, dt)  # update_reference, then compute_wrench
        if not all(flags):  # no swing leg: nothing to plan, and eq. 5's PD is not used
            self._swing_errors(hf.p_wb, hf.yaw)
        tau = self._tau if out is None else out
        qp = self.qp
        if qp.params.unconstrained_first:  # the QP's closed form and eq. 5 in one pass
            if _closed_form_kernel(hf.p_wb, wrench, inp.dyn.h, inp.v, tau, *self._closed_form):
                if True in flags:  # (no stance foot: no solve, as in ForceQP.solve)
                    qp.closed_form += 1
                return tau
        np.subtract(self.p_feet, hf.p_wb, out=self._p_rel)
        np.copyto(self.f_ground, qp.solve(wrench, self._p_rel, self.stance, closed_form=False))
        rows = self._leg_rows
        if self._h_of is not inp.dyn:  # h is the dynamics' one buffer: its leg rows, once
            self._h_of, self._h_legs = inp.dyn, inp.dyn.h[rows].reshape(4, 3)
        h_legs = self._h_legs if isinstance(rows, slice) else inp.dyn.h[rows].reshape(4, 3)
        return self.legs.compute(
            self._j_legs, self.f_ground, self.stance, self._p_err, self._v_err,
            h_legs, v[rows].reshape(4, 3), tau,
        )  # fmt: skip

    def _advance_clock(self, t: float) -> float:
        if self._t_prev is None:
            self._t_prev = t
            return 0.0
        dt = min(0.01, max(0.0, t - self._t_prev))
        self._t_prev = t
        return dt

    def _read_feet(self, dyn: RobotDynamics, v: FloatArray) -> None:
        """Foot positions, velocities and leg Jacobian blocks, world-aligned."""
        dyn.linear_kinematics(self._feet, v, self.p_feet, self._j_feet, self._v_feet_flat)
        if self._j_legs_flat is not None:  # (4, 3, 3) blocks, gathered (else a view)
            np.take(self._j_feet, self._leg_block, out=self._j_legs_flat)
        if not self._started:
            self.swing.lift_off(np.ones(4, dtype=bool), self.p_feet)
            self._started = True

    def _swing_errors(self, p_base: FloatArray, yaw: float) -> None:
        """The swing legs' trajectories and the swing PD's errors (eq. 5), compiled."""
        gait, trunk = self.gait, self.trunk
        self.swing.errors(
            self.stance, gait.swing_phase, p_base, yaw, trunk.v_w, trunk.v_ref_w,
            trunk.yaw_rate_ref, gait.swing_duration, gait.stance_duration, self.p_feet,
            self._v_feet, self._p_err, self._v_err,
        )  # fmt: skip


@kernel
def _closed_form_kernel(
    p_wb: FloatArray, wrench: FloatArray, h: FloatArray, v: FloatArray, tau: FloatArray,
    p_feet: FloatArray, stance: NDArray[np.bool_], reg: FloatArray, mu: float, f_min: float,
    f_max: float, forces: FloatArray, f_ground: FloatArray, p_rel: FloatArray,
    j_legs: FloatArray, p_err: FloatArray, v_err: FloatArray, kp: FloatArray, kd: FloatArray,
    leg_v: NDArray[np.intp], gravity_comp: bool, kd_stance: float, tau_max: FloatArray,
    f_foot: FloatArray, unclipped: FloatArray, gather: FloatArray,
) -> bool:  # fmt: skip
    """The ground forces and the leg torques of a tick whose QP has a feasible unconstrained
    optimum, compiled (numba): the feet relative to the base ``p_rel``, the QP's closed form
    (:func:`~sag_app.control.force_qp._unconstrained_kernel`) into ``forces`` and ``f_ground``,
    the legs' rows of ``h`` and ``v`` (``leg_v`` (12,)) into ``gather`` (2, 4, 3), then eq. 5
    (:func:`~sag_app.control.legs._eq5_kernel`). False when the optimum is infeasible (then
    only ``p_rel`` and ``forces`` are written: the solver's turn)."""
    for i in range(4):
        for c in range(3):
            p_rel[i, c] = p_feet[i, c] - p_wb[c]
    if not _unconstrained_kernel(wrench, p_rel, stance, reg, mu, f_min, f_max, forces):
        return False
    for i in range(4):
        for c in range(3):
            f_ground[i, c] = forces[i, c]
            k = leg_v[3 * i + c]
            gather[0, i, c], gather[1, i, c] = h[k], v[k]
    _eq5_kernel(j_legs, f_ground, stance, p_err, v_err, kp, kd, gather[0], gather[1],
                gravity_comp, kd_stance, tau_max, f_foot, unclipped, tau)  # fmt: skip
    return True
