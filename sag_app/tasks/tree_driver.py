"""The tree consumer of the mission: refresh the mission context from the snapshot, tick."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from py_trees.common import Status

from sag_app.control.visual_servo import VisualServo
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.geometry import world_to_h, yaw_of_quat_xyzw
from sag_app.mission.phases import PhaseLog
from sag_app.mission.registry import build_registry
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel, models_dir
from sag_app.robot.state import RobotState
from sag_app.tree.loader import load_tree
from sag_app.tree.ticker import TreeTicker

PHASES = ("Search", "Approach", "Grasp")  # the SubTree node names of trees/sag.xml


def arm_geometry(robot: RobotModel) -> ArmGeometry:
    """Shoulder position in the base frame and home wrist angles, from the model at home."""
    dyn = RobotDynamics(robot)
    dyn.update(robot.q_home, np.zeros(robot.pin.nv))
    shoulder = dyn.frame_position(robot.index.frame_shoulder) - robot.q_home[0:3]
    wrist_q = np.asarray(robot.index.arm_q[4:], dtype=np.intp)
    return ArmGeometry(shoulder.copy(), wrist_q)


def tree_path(name: str) -> Path:
    """A tree file, relative to the repository root unless absolute."""
    path = Path(name)
    return path if path.is_absolute() else models_dir().parent / path


class TreeDriver:
    """The tree consumer: refresh the mission context from the snapshot, tick the tree."""

    def __init__(self, robot: RobotModel, ctx: MissionContext, servo: VisualServo) -> None:
        self.robot, self.ctx, self.servo = robot, ctx, servo
        self.dyn = RobotDynamics(robot)
        registry = build_registry()
        self.ticker = TreeTicker(load_tree(tree_path(ctx.params.tree), registry))
        self.phases = PhaseLog(PHASES)
        last = [n for n in self.ticker.root.iterate() if n.name == PHASES[-1]]
        self._last_phase = last[0] if last else None
        self._last_detection_t = -math.inf

    def setup(self, refs: object) -> None:
        """Hand the leaves their handles."""
        self.ticker.setup(mission=self.ctx, refs=refs)

    def __call__(self, state: RobotState) -> None:
        """One tree tick at the snapshot's time."""
        self._refresh(state)
        self.ticker.tick(state.t)
        last = self._last_phase
        finished = last is not None and last.status == Status.SUCCESS
        self.phases.update(state.t, self.ticker.active_path(), self.ticker.done, finished)

    def _refresh(self, state: RobotState) -> None:
        ctx, ix = self.ctx, self.robot.index
        ctx.state = state
        det = self.servo.last_detection
        if det is not None and det.t > self._last_detection_t:
            ctx.tracker.update(det)
            self._last_detection_t = det.t
        self.dyn.update(state.q, state.v)
        p_base, yaw = state.base_pos, yaw_of_quat_xyzw(state.base_quat_xyzw)
        ctx.p_wr_h = world_to_h(self.dyn.frame_position(ix.frame_wr), p_base, yaw)
        ctx.p_ee_h = world_to_h(self.dyn.frame_position(ix.frame_ee), p_base, yaw)
        optical_z = -self.dyn.frame_rotation(ix.frame_camera)[:, 2]  # MuJoCo cameras look at -z
        ctx.camera_yaw = math.atan2(optical_z[1], optical_z[0])
