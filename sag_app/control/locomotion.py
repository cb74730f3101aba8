"""Locomotion controller: gait schedule → trunk wrench → ground forces → leg torques.

One call per 1 kHz tick (paper Sec. II-B, II-C)::

    stance/swing  ← gait schedule (+ early touchdown from contacts)
    W_b^d         ← trunk PD (eqs. 3-4) + h_b + M_bj q̈_j feed-forward (eq. 1)
    F_g           ← QP (eq. 2) over the stance feet
    tau_l         ← -J_lᵀ F_g + swing PD + h_l (eq. 5), clipped

The caller owns the clock and the model update: :meth:`LocomotionController.compute` expects
``dyn`` already updated at ``(state.q, state.v)`` for this tick. Every buffer is allocated in the
constructor.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sag_app.control.force_qp import ForceQP
from sag_app.control.gait import GaitSchedule
from sag_app.control.legs import LegController
from sag_app.control.locomotion_params import LocomotionParams
from sag_app.control.references import BaseReference
from sag_app.control.swing import SwingPlanner
from sag_app.control.trunk import TrunkController, yaw_of
from sag_app.errors import ModelError
from sag_app.robot import names
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel
from sag_app.robot.state import RobotState

FloatArray = NDArray[np.float64]


def nominal_feet_base(robot: RobotModel) -> FloatArray:
    """Foot positions (4, 3) in the base frame at the home configuration [m]."""
    data = robot.pin.createData()
    pin.framesForwardKinematics(robot.pin, data, robot.q_home)
    base = data.oMf[_trunk_frame(robot)]
    feet = [data.oMf[int(f)].translation for f in robot.index.frame_feet]
    return np.array([base.rotation.T @ (p - base.translation) for p in feet])


def _trunk_frame(robot: RobotModel) -> int:
    if not robot.pin.existFrame(names.TRUNK_BODY):
        raise ModelError(f"pinocchio model has no frame named {names.TRUNK_BODY!r}")
    return int(robot.pin.getFrameId(names.TRUNK_BODY))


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
        self._trunk_frame = _trunk_frame(robot)
        self._feet = [int(f) for f in robot.index.frame_feet]
        self._leg_v = np.asarray(robot.index.leg_v)
        self._leg_j = self._leg_v - 6  # leg columns among the joints
        self.stance = np.ones(4, dtype=bool)
        self.f_ground = np.zeros((4, 3))
        self.p_feet = np.zeros((4, 3))
        self._v_feet = np.zeros((4, 3))
        self._j_legs = np.zeros((4, 3, 3))
        self._j_feet = np.zeros((12, robot.pin.nv))
        rows = np.arange(12).reshape(4, 3, 1)
        cols = self._leg_v[:, None, :]
        self._leg_block = (rows * robot.pin.nv + cols).ravel()  # flat indices into _j_feet
        self._started = False
        self._p_rel = np.zeros((4, 3))
        self._p_err = np.zeros((4, 3))
        self._v_err = np.zeros((4, 3))
        self._v_w = np.zeros(3)
        self._w_w = np.zeros(3)
        self._tau = np.zeros((4, 3))
        self._t_prev: float | None = None

    @property
    def metrics(self) -> dict[str, int]:
        """Counters for ``metrics.json``."""
        return {"qp_failures": self.qp.failures, "qp_cold_retries": self.qp.cold_retries}

    def compute(
        self,
        state: RobotState,
        dyn: RobotDynamics,
        ref: BaseReference,
        out: FloatArray | None = None,
    ) -> FloatArray:
        """Leg torques for this tick.

        Args:
            state: measured state (pinocchio conventions).
            dyn: rigid-body terms already updated at ``(state.q, state.v)``.
            ref: the base reference.
            out: optional (4, 3) array for the torques; else an internal buffer.

        Returns:
            (4, 3) joint torques [N m], legs FL, FR, RL, RR x (HAA, HFE, KFE).
        """
        dt = self._advance_clock(state.t)
        q, v = state.q, state.v
        self.gait.update(dt, ref.gait)
        self.gait.stance_with_contact(state.foot_contact, self.stance)
        rot = dyn.frame_rotation(self._trunk_frame)
        p_base = q[0:3]
        yaw = yaw_of(rot)
        self._read_feet(dyn, v)
        if self.gait.lift_off.any():
            self.swing.lift_off(self.gait.lift_off, self.p_feet)
        trunk = self.trunk
        trunk.update_reference(ref, p_base, yaw, dt)
        np.matmul(rot, v[0:3], out=self._v_w)
        np.matmul(rot, v[3:6], out=self._w_w)
        trunk.coupling_mask[self._leg_j] = ~self.stance[:, None]
        m, h = dyn.M, dyn.h
        wrench = trunk.compute_wrench(
            rot, p_base, self._v_w, self._w_w, m[0:6, 6:], h[0:6], v[6:], dt
        )
        np.subtract(self.p_feet, p_base, out=self._p_rel)
        np.copyto(self.f_ground, self.qp.solve(wrench, self._p_rel, self.stance))
        self._swing_errors(p_base, yaw)
        tau = self._tau if out is None else out
        leg_v = self._leg_v
        return self.legs.compute(
            self._j_legs, self.f_ground, self.stance, self._p_err, self._v_err,
            h[leg_v], v[leg_v], tau,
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
        j_feet = self._j_feet
        for i, frame in enumerate(self._feet):
            j_feet[3 * i : 3 * i + 3] = dyn.jacobian(frame)[0:3]
            self.p_feet[i] = dyn.frame_position(frame)
        np.matmul(j_feet, v, out=self._v_feet.reshape(12))
        # (4, 3, 3) blocks: rows of leg i, columns of leg i's joints
        self._j_legs.reshape(36)[:] = j_feet.take(self._leg_block)
        if not self._started:
            self.swing.lift_off(np.ones(4, dtype=bool), self.p_feet)
            self._started = True

    def _swing_errors(self, p_base: FloatArray, yaw: float) -> None:
        gait, trunk = self.gait, self.trunk
        swinging = ~self.stance
        self.swing.plan(
            gait.swing_phase, swinging, p_base, yaw, self._v_w, trunk.v_ref_w,
            trunk.yaw_rate_ref, gait.swing_duration, gait.stance_duration,
        )  # fmt: skip
        np.subtract(self.swing.p_des, self.p_feet, out=self._p_err)
        np.subtract(self.swing.v_des, self._v_feet, out=self._v_err)
