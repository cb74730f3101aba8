"""Build the frozen :class:`RobotState` from ``MjData`` through the resolved name maps."""

from __future__ import annotations

from itertools import chain

import mujoco
import numpy as np
from numpy.typing import NDArray

from sag_app.robot.model import RobotModel
from sag_app.robot.state import RobotState


class StateReader:
    """Reads the robot's part of ``MjData`` into a :class:`RobotState` (pinocchio conventions)."""

    def __init__(self, robot: RobotModel) -> None:
        self._robot = robot
        feet = [int(g) for g in robot.index.foot_geoms]
        self._gripper_act = np.asarray(robot.index.gripper_act, dtype=np.int64)
        self._feet = frozenset(feet)
        self._foot_bits = {g: 0 for g in feet}  # geom -> the feet it is, one bit per foot
        for k, g in enumerate(feet):
            self._foot_bits[g] |= 1 << k
        # the contact flags of every set of feet, read-only: snapshots share them
        self._by_bits = tuple(_flags(bits, len(feet)) for bits in range(1 << len(feet)))
        self._views_of: mujoco.MjData | None = None
        self._views = (np.zeros(0), np.zeros(0), np.zeros(0))  # see _bind

    def read(
        self,
        data: mujoco.MjData,
        tau: NDArray[np.float64],
        contact_pairs: list[list[int]] | None = None,
    ) -> RobotState:
        """Snapshot of the robot at ``data.time``; ``tau`` is the last command applied.

        ``contact_pairs``: ``data``'s contacts as geom pairs when the caller already holds them
        (:attr:`Simulation.contact_pairs`); else they are read from ``data``.
        """
        if self._views_of is not data:
            self._bind(data)
        qpos, qvel, actuator_force = self._views
        q, v = self._robot.mj_to_pin(qpos, qvel)
        return RobotState(
            t=float(data.time),
            q=q,
            v=v,
            tau=np.array(tau, dtype=np.float64),
            foot_contact=self._foot_contacts(
                data.contact.geom.tolist() if contact_pairs is None else contact_pairs
            ),
            finger_force=actuator_force[self._gripper_act],  # a gather: already a copy
        )

    def _bind(self, data: mujoco.MjData) -> None:
        """Views on the arrays read every tick, made once per ``MjData`` (they never move)."""
        self._views_of = data
        self._views = (data.qpos, data.qvel, data.actuator_force)

    def _foot_contacts(self, pairs: list[list[int]]) -> NDArray[np.bool_]:
        # the feet among the contacts' geoms: a set intersection at C level on Python ints
        touching = self._feet.intersection(chain.from_iterable(pairs))
        bits = 0
        for geom in touching:
            bits |= self._foot_bits[geom]
        return self._by_bits[bits]


def _flags(bits: int, n: int) -> NDArray[np.bool_]:
    """``bits`` as n read-only booleans, bit k first."""
    flags = np.array([bool(bits >> k & 1) for k in range(n)], dtype=bool)
    flags.flags.writeable = False
    return flags
