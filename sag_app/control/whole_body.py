"""Whole-body controller: the sim's :class:`~sag_app.sim.loop.Controller` at 1 kHz.

Per tick: update the rigid-body terms once (:class:`RobotDynamics`) and the Horizontal Frame,
then ask each layer for its part of the command vector (layout of ``names.CMD_*``): leg torques
from the injected leg layer (the locomotion controller, or :class:`LegPostureHold` in tests),
wrist joint targets from the :class:`VisualServo` layer (in the servoed wrist modes, from the
latest camera detection), arm torques from :class:`ArmController`, finger targets from
:class:`GripperController`. Layers return their commands; none writes another's attributes.
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from sag_app import compiled
from sag_app.control.arm import ArmController
from sag_app.control.fastmath import as_slice
from sag_app.control.gripper import GripperController
from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.control.inputs import ControlInput
from sag_app.control.references import BaseReference, References
from sag_app.control.visual_servo import DetectionSource, VisualServo
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel
from sag_app.robot.names import CMD_ARM, CMD_GRIPPER, CMD_LEGS, N_COMMANDS
from sag_app.robot.state import RobotState

__all__ = ["LegLayer", "LegPostureHold", "WholeBodyController"]

FloatArray = NDArray[np.float64]


class LegLayer(Protocol):
    """What the whole-body controller needs from a leg controller."""

    def compute(
        self, inp: ControlInput, ref: BaseReference, out: FloatArray | None = None
    ) -> FloatArray:
        """Leg torques (4, 3) [N m], legs FL, FR, RL, RR x (HAA, HFE, KFE)."""
        ...


class LegPostureHold:
    """Stand-in leg layer: home posture PD plus the stance feed-forward of eq. 5, clipped.

    ``τ_l = k_p (q_0 − q) − k_d q̇ − J_lᵀ F_g`` with ``F_g = (0, 0, m g / 4)`` per foot, the
    robot's weight shared evenly (no QP, no gait): keeps a standing robot up for arm and vision
    tests without the locomotion stack.

    Args:
        robot: the loaded robot.
        kp: joint stiffness [N m/rad]; kd: joint damping [N m s/rad].
        weight_ff: add the weight-sharing feed-forward.
    """

    def __init__(
        self, robot: RobotModel, kp: float = 600.0, kd: float = 30.0, weight_ff: bool = True
    ) -> None:
        ix = robot.index
        self._q = np.asarray(ix.leg_q)
        self._v = np.asarray(ix.leg_v)
        self._q0 = robot.q_home[self._q].copy()
        self._kp, self._kd = kp, kd
        g = float(np.linalg.norm(robot.pin.gravity.linear))
        self._f_z = robot.mass * g / 4.0 if weight_ff else 0.0  # F_g = (0, 0, f_z) per foot
        self._feet = [int(f) for f in ix.frame_feet]
        nv = robot.pin.nv
        self._jz = np.zeros(4 * nv)  # row z of the four foot Jacobians, end to end
        self._leg_cols = np.arange(4)[:, None] * nv + self._v  # (4, 3) leg i's joints in row i
        ctrlrange = robot.mj.actuator_ctrlrange[ix.leg_act.ravel()]
        self._limit = np.abs(ctrlrange).max(axis=1).reshape(4, 3)
        self._tau = np.zeros((4, 3))

    def compute(
        self, inp: ControlInput, ref: BaseReference, out: FloatArray | None = None
    ) -> FloatArray:
        """Posture springs and weight sharing (the base reference is ignored)."""
        del ref
        tau = self._tau if out is None else out
        tau[:] = self._kp * (self._q0 - inp.q[self._q]) - self._kd * inp.v[self._v]
        dyn = inp.dyn
        np.concatenate([dyn.jacobian(frame)[2] for frame in self._feet], out=self._jz)
        # eq. 5 stance with F_g = (0, 0, f_z): tau_l -= f_z (row z of J_l), the four legs at once
        tau -= self._f_z * self._jz.take(self._leg_cols)
        np.clip(tau, -self._limit, self._limit, out=tau)
        return tau


class WholeBodyController:
    """Legs + arm + gripper → the (21,) robot command vector.

    Args:
        robot: the loaded robot.
        arm: the arm controller.
        legs: the leg layer (e.g. ``LocomotionController(robot, params)``).
        gripper: the gripper controller (default: built from ``robot``).
        servo: the visual-servo layer (None: the servoed wrist modes hold ``q_wr_d``).
        detections: where the servo reads the camera's latest detection.

    Attributes:
        dyn: the rigid-body terms of the last tick (shared with every layer).
        hf: the Horizontal Frame of the last tick.
        cost_s: wall time of the last :meth:`compute` [s]; ``cost_total_s``, ``n_ticks``.
    """

    def __init__(
        self,
        robot: RobotModel,
        arm: ArmController,
        legs: LegLayer,
        gripper: GripperController | None = None,
        servo: VisualServo | None = None,
        detections: DetectionSource | None = None,
    ) -> None:
        compiled.start()  # numba's start-up here, not in the first tick
        self.robot = robot
        self.arm = arm
        self.legs = legs
        self.gripper = gripper or GripperController(robot)
        self.servo = servo
        self.detections = detections
        self.dyn = RobotDynamics(robot)
        self.hf = HorizontalFrame(robot.pin.nv)
        self._cmd = np.zeros(N_COMMANDS)
        self._legs = np.array(CMD_LEGS)
        legs_slice = as_slice(self._legs)  # (4, 3) row-major run: the legs write in place
        self._legs_in_place = isinstance(legs_slice, slice)
        self._leg_tau = (
            self._cmd[legs_slice].reshape(4, 3) if self._legs_in_place else np.zeros((4, 3))
        )
        self._arm = slice(CMD_ARM[0], CMD_ARM[-1] + 1)
        self._grip = slice(CMD_GRIPPER[0], CMD_GRIPPER[-1] + 1)
        self._cmd_arm, self._cmd_grip = self._cmd[self._arm], self._cmd[self._grip]  # views
        self.cost_s = 0.0
        self.cost_total_s = 0.0
        self.n_ticks = 0

    def compute(self, state: RobotState, refs: References) -> FloatArray:
        """The command vector (21,) for this tick (an internal buffer, valid until the next)."""
        start = time.perf_counter()
        self.dyn.update(state.q, state.v)
        self.hf.update(self.dyn)
        inp = ControlInput(state, self.dyn, self.hf)
        legs = self.legs.compute(inp, refs.base, self._leg_tau)
        if legs is not self._leg_tau or not self._legs_in_place:
            self._cmd[self._legs] = legs
        arm_ref = refs.arm  # one read: a consistent reference for the whole tick
        target = None
        if self.servo is not None:
            det = None if self.detections is None else self.detections.latest_detection
            target = self.servo.compute(inp, arm_ref, det)
        self.arm.compute(inp, arm_ref, target, self._cmd_arm)
        self.gripper.compute(refs.gripper, self._cmd_grip)
        self.cost_s = time.perf_counter() - start
        self.cost_total_s += self.cost_s
        self.n_ticks += 1
        return self._cmd
