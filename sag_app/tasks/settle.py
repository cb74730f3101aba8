"""Settle: the robot starts standing and is held by joint posture springs only (to home).

With ``kp = 0`` the joints are damped only and the robot sinks to the floor; with the default
springs it stands. No trunk or arm controller is involved: it exercises the model, contacts, the
camera and the recorder before the real controllers exist.
"""

from __future__ import annotations

import numpy as np

from sag_app.control.references import References
from sag_app.robot.names import CMD_ARM, CMD_GRIPPER, CMD_LEGS, N_COMMANDS
from sag_app.robot.state import RobotState
from sag_app.tasks.base import TaskContext, TaskParts


class JointPostureHold:
    """τ = kp (q₀ − q) − kd q̇ on legs and arm, clipped to the torque limits; gripper open."""

    def __init__(self, ctx: TaskContext) -> None:
        index = ctx.robot.index
        params = ctx.scenario.settle
        self._legs = np.array(CMD_LEGS).ravel()
        self._arm = np.array(CMD_ARM)
        self._q_idx = np.concatenate([index.leg_q.ravel(), index.arm_q])
        self._v_idx = np.concatenate([index.leg_v.ravel(), index.arm_v])
        self._cmd_idx = np.concatenate([self._legs, self._arm])
        self._q0 = ctx.robot.q_home[self._q_idx]
        self._kp, self._kd = params.kp, params.damping
        ctrlrange = ctx.robot.mj.actuator_ctrlrange[index.actuators]
        self._limit = np.abs(ctrlrange).max(axis=1)[self._cmd_idx]
        self._cmd = np.zeros(N_COMMANDS)
        self._cmd[list(CMD_GRIPPER)] = ctx.robot.ctrl_home[list(CMD_GRIPPER)]

    def compute(self, state: RobotState, refs: References) -> np.ndarray:
        """Posture springs and dampers."""
        del refs
        tau = self._kp * (self._q0 - state.q[self._q_idx]) - self._kd * state.v[self._v_idx]
        self._cmd[self._cmd_idx] = np.clip(tau, -self._limit, self._limit)
        return self._cmd


def build(ctx: TaskContext) -> TaskParts:
    """The settle task: posture hold, no goal."""
    return TaskParts(controller=JointPostureHold(ctx))
