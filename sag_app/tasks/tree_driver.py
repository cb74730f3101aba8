"""The tree consumer of the mission: refresh the mission context from the snapshot, tick."""

from __future__ import annotations

from collections.abc import Callable

import pinocchio as pin
from py_trees.common import Status

from sag_app.mission.context import GaitStop, MissionContext
from sag_app.mission.leaf_registry import build_registry
from sag_app.mission.phases import PHASES, SAFE_STOP, PhaseLog
from sag_app.resources import data_path
from sag_app.robot.frames import camera_yaw, world_to_h, yaw_of_quat_xyzw
from sag_app.robot.model import RobotModel
from sag_app.robot.state import RobotState
from sag_app.sim.camera import CameraSensor
from sag_app.tree.loader import load_tree
from sag_app.tree.ticker import TreeTicker

#: the robot's own report that its legs stopped for a motor: (joint, time [s]) or None
GaitStopped = Callable[[], tuple[str, float] | None]


#: the wrist servo's largest commanded rate over its bound since the last call
WristDemand = Callable[[], float]


def _gait_runs() -> tuple[str, float] | None:
    return None


def _no_demand() -> float:
    return 0.0


class TreeDriver:
    """The tree consumer: refresh the mission context from the snapshot, tick the tree.

    Args:
        robot: the robot model (frame ids, the pinocchio model).
        ctx: the mission context the leaves read.
        camera: the camera whose latest detection feeds the object tracker.
        gait_stopped: the locomotion controller's latched torque monitor
            (``TorqueMonitor.tripped``), read at every tick into ``ctx.gait_stop``; robot-side
            state like the camera's detections (in realtime mode read from the tree's thread:
            one attribute, set once).
        wrist_demand: the visual servo's rate demand (``VisualServo.take_demand``), read at
            every tick into ``ctx.motion_scale`` (:meth:`MissionContext.yield_to_wrist`).
        period_s: the tree's tick period [s].
    """

    def __init__(
        self,
        robot: RobotModel,
        ctx: MissionContext,
        camera: CameraSensor,
        gait_stopped: GaitStopped = _gait_runs,
        wrist_demand: WristDemand = _no_demand,
        period_s: float = 0.02,
    ) -> None:
        self.robot, self.ctx, self.camera = robot, ctx, camera
        self._gait_stopped = gait_stopped
        self._wrist_demand, self._period = wrist_demand, period_s
        # frame poses only, at the tree's snapshot (the controller's terms are a tick older
        # when the tree is served, and belong to the sim thread in realtime mode)
        self._data = robot.pin.createData()
        registry = build_registry()
        self.ticker = TreeTicker(load_tree(data_path(ctx.params.tree), registry))
        self.phases = PhaseLog((*PHASES, SAFE_STOP))
        last = [n for n in self.ticker.root.iterate() if n.name == PHASES[-1]]
        self._last_phase = last[0] if last else None
        self._points_t = -1.0  # time of the last depth frame put into the obstacle map [s]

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
        detection = self.camera.latest_detection  # read once: the camera publishes on the sim
        if detection is not None:  # thread (realtime: concurrently)
            ctx.tracker.update(detection)
        points = self.camera.latest_points
        if ctx.obstacles is not None and points is not None and points.t > self._points_t:
            self._points_t = points.t
            ctx.obstacles.insert(points.points_b, points.state)
        pin.framesForwardKinematics(self.robot.pin, self._data, state.q)
        oMf = self._data.oMf
        p_base, yaw = state.base_pos, yaw_of_quat_xyzw(state.base_quat_xyzw)
        if not ctx.way_yaws:  # the start's heading: its view and the front pan look along it
            ctx.way_yaws.append(yaw)
        ctx.p_wr_h = world_to_h(oMf[ix.frame_wr].translation, p_base, yaw)
        ctx.p_ee_h = world_to_h(oMf[ix.frame_ee].translation, p_base, yaw)
        ctx.camera_yaw = camera_yaw(oMf[ix.frame_camera].rotation)
        ctx.note_sighting()
        ctx.yield_to_wrist(self._wrist_demand(), self._period)
        if ctx.gait_stop is None:
            stopped = self._gait_stopped()
            if stopped is not None:
                ctx.gait_stop = GaitStop(*stopped)
