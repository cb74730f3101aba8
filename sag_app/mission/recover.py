"""Recovery after a missed grasp (paper Sec. III-C does not fail; a real gripper does):
back the open hand off the object, then find the object again before the next attempt."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from sag_app.control.references import WristMode
from sag_app.mission.approach import TargetLeaf
from sag_app.mission.grasp import approach_direction
from sag_app.tree.ports import BlackboardRef

#: the backed-off wrist point also rises this much, clear of the support [m]
BACKOFF_RISE_M = 0.05
#: the back-off counts as done this close to its goal [m]
BACKOFF_TOL_M = 0.04


class BackOff(TargetLeaf):
    """Wrist point back by ``backoff`` [m] horizontally away from the object and up by
    :data:`BACKOFF_RISE_M`, the wrist joints held (vision still too close to servo); the base
    stands. SUCCESS once there (settled)."""

    def __init__(self, name: str, target: BlackboardRef) -> None:
        super().__init__(name, target)
        self._goal = np.zeros(3)
        self._q_wrist = np.zeros(3)

    def initialise(self) -> None:
        """Fix the backed-off wrist point and the wrist joints from where they are."""
        super().initialise()
        u = approach_direction(self.ctx.arm.shoulder_b, self.object_h(), 0.0)
        self._goal = self.ctx.p_wr_h - self.ctx.params.backoff * u
        self._goal[2] += BACKOFF_RISE_M
        self._q_wrist = self.ctx.q_wrist()

    def update(self) -> Status:
        """Hold the goal; SUCCESS once reached."""
        self.write_arm(self._goal, WristMode.HOLD, q_wr_d=self._q_wrist)
        self.stand()
        close = np.linalg.norm(self.ctx.p_wr_h - self._goal) < BACKOFF_TOL_M
        return Status.SUCCESS if self.held_for(bool(close)) else Status.RUNNING


class LookForObject(TargetLeaf):
    """Re-acquire: the wrist point stays, the look-at servo points the camera at the last
    estimate ``target``; SUCCESS at the first detection made after this leaf started (the
    estimate is then fresh, taken by a still camera). Bound it with a ``Timeout``."""

    def __init__(self, name: str, target: BlackboardRef) -> None:
        super().__init__(name, target)
        self._wr = np.zeros(3)

    def initialise(self) -> None:
        """Hold the wrist point where it is."""
        super().initialise()
        self._wr = self.ctx.p_wr_h.copy()

    def update(self) -> Status:
        """Look; SUCCESS once seen again."""
        self.write_look(self._wr, self.object_h())
        self.stand()
        seen = self.ctx.tracker.last_seen_t > self.t_start
        return Status.SUCCESS if seen else Status.RUNNING
