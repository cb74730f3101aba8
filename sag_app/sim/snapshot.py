"""Build the frozen :class:`RobotState` from ``MjData`` through the resolved name maps."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from sag_app.robot.model import RobotModel
from sag_app.robot.state import RobotState


class StateReader:
    """Reads the robot's part of ``MjData`` into a :class:`RobotState` (pinocchio conventions)."""

    def __init__(self, robot: RobotModel) -> None:
        self._robot = robot
        self._foot_geoms = np.asarray(robot.index.foot_geoms, dtype=np.int64)
        self._gripper_act = np.asarray(robot.index.gripper_act, dtype=np.int64)
        self._touching = np.zeros(robot.mj.ngeom, dtype=bool)

    def read(self, data: mujoco.MjData, tau: NDArray[np.float64]) -> RobotState:
        """Snapshot of the robot at ``data.time``; ``tau`` is the last command applied."""
        q, v = self._robot.mj_to_pin(data.qpos, data.qvel)
        return RobotState(
            t=float(data.time),
            q=q,
            v=v,
            tau=np.array(tau, dtype=np.float64),
            foot_contact=self._foot_contacts(data),
            finger_force=data.actuator_force[self._gripper_act],  # a gather: already a copy
        )

    def _foot_contacts(self, data: mujoco.MjData) -> NDArray[np.bool_]:
        touching = self._touching
        touching[:] = False
        if data.ncon:
            touching[data.contact.geom] = True  # (ncon, 2) geom ids of the active contacts
        return touching[self._foot_geoms]
