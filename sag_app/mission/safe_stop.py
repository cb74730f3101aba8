"""The mission's guard on the legs: once they stopped for a motor, a safe stop replaces the task.

The locomotion controller's torque monitor (:mod:`sag_app.control.torque_monitor`) latches when
a leg motor falls short of its command; the legs then hold a lowered stand whatever the base
reference says. The tree senses it through ``MissionContext.gait_stop`` (robot-side state,
refreshed every tick by the tree driver): :class:`GaitRunning` fails from then on, and
``trees/sag.xml`` folds the arm (``ArmPosture`` ``fold``: the Search's home reference, the
gripper untouched) and ends the mission in FAILURE (``failure`` ``motor_fault``).
"""

from __future__ import annotations

from py_trees.common import Status

from sag_app.mission.leaf import MissionLeaf


class GaitRunning(MissionLeaf):
    """Condition: the legs walk on command (SUCCESS), or stopped for a motor (FAILURE, latched
    by the monitor: never SUCCESS again)."""

    def update(self) -> Status:
        """SUCCESS while no leg motor fell short; the feedback says which one did and when."""
        stop = self.ctx.gait_stop
        if stop is None:
            self.feedback_message = "gait running"
            return Status.SUCCESS
        self.feedback_message = f"gait stopped: {stop.joint} fell short at t = {stop.t:.3f} s"
        return Status.FAILURE
