"""Success of a grasp: the target (the bottle, or the object ``target`` names) lifted >= 10 cm
above its support and held by the gripper's friction (both pads touching it, nobody else
holding it) for 2 s without interruption."""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from sag_app.robot.model import RobotModel
from sag_app.sim.contacts import TouchProbe
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.objects import BOTTLE_BODY

LIFT_M = 0.10
HOLD_S = 2.0


class GraspMonitor(Handler):
    """Watches the bottle and the pads.

    Args:
        model: the world model (with a body named ``bottle``).
        robot: the robot (pad geoms).
        someone_holds: True while a person holds the bottle (their weld does not count).
        end_after_s: once successful, mark the simulation finished this much later (None:
            never), so that a run ends a little after its outcome is known...
        robot_done: ...and once this says the robot has finished too (the mission tree's
            root no longer RUNNING: its own verdict, from what it senses, comes after the
            carry's hold), if given; the scenario's duration bounds the wait.
        target: the body name of the object the task asks for (:func:`target_body`).

    Attributes:
        support_z: height of the bottle's bottom when it was last at rest on something [m].
        held_since: start of the current held-and-lifted interval [s], or None.
        success_t: time the 2 s hold completed [s], or None.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        robot: RobotModel,
        someone_holds: Callable[[], bool],
        end_after_s: float | None = None,
        robot_done: Callable[[], bool] | None = None,
        target: str = BOTTLE_BODY,
    ) -> None:
        self._end_after = end_after_s
        self._robot_done = robot_done
        self._bottle = int(model.body(target).id)
        bottle_geoms = np.flatnonzero(model.geom_bodyid == self._bottle)
        self._gripped = TouchProbe(model, np.asarray(robot.index.pad_geoms), bottle_geoms)
        self._someone_holds = someone_holds
        self.support_z: float | None = None
        self.held_since: float | None = None
        self.grasp_t: float | None = None
        self.success_t: float | None = None
        self.max_lift_m = 0.0
        self._views_of: mujoco.MjData | None = None
        self._xpos = np.zeros(3)  # the bottle's row of data.xpos, a live view (see _bind)
        self._cvel = np.zeros(6)  # and of data.cvel

    def after_step(self, sim: Simulation) -> None:
        """Update the hold timer."""
        end_after = self._end_after
        if self.success_t is not None and end_after is not None:
            done = self._robot_done
            if sim.time >= self.success_t + end_after and (done is None or done()):
                sim.finished = True  # never cleared: another handler may have set it too
        if self._views_of is not sim.data:
            self._bind(sim.data)
        z = float(self._xpos[2])
        gripped = self._gripped.touches(sim.contact_pairs)
        if self.support_z is None or (not gripped and self._at_rest()):
            self.support_z = z
        lift = z - self.support_z
        if gripped:
            self.max_lift_m = max(self.max_lift_m, lift)
        held = gripped and lift >= LIFT_M and not self._someone_holds()
        if not held:
            self.held_since = None
            return
        if self.held_since is None:
            self.held_since = sim.time
        if self.success_t is None and sim.time - self.held_since >= HOLD_S:
            self.success_t = sim.time
            self.grasp_t = self.held_since

    def metrics(self) -> dict[str, object]:
        """``success``, ``time_to_grasp_s`` (start of the successful hold), ``max_lift_m``."""
        return {
            "success": self.success_t is not None,
            "time_to_grasp_s": self.grasp_t,
            "max_lift_m": round(self.max_lift_m, 4),
        }

    def _bind(self, data: mujoco.MjData) -> None:
        """Views on the bottle's rows, made once per ``MjData`` (its arrays never move)."""
        self._views_of = data
        self._xpos, self._cvel = data.xpos[self._bottle], data.cvel[self._bottle]

    def _at_rest(self) -> bool:
        cvel = self._cvel
        return math.sqrt(float(cvel.dot(cvel))) < 1e-3  # np.linalg.norm's sum, without its wrapper
