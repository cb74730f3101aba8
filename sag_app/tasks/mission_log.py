"""What a mission run shows in rerun beside the camera: detection box and mask, IBVS features,
the base path, the current phase and the tree's status."""

from __future__ import annotations

import numpy as np
import rerun as rr

from sag_app.control.visual_servo import VisualServo
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.recorder import RerunRecorder
from sag_app.tasks.tree_driver import TreeDriver

TREE_LOG_PERIOD_S = 0.5  # the tree's unicode snapshot, at most this often [s]


class MissionLog(Handler):
    """Logs mission data to the run's recording (nothing when recording is off)."""

    def __init__(
        self, recorder: RerunRecorder, camera: CameraSensor, servo: VisualServo, driver: TreeDriver
    ) -> None:
        self.rec = recorder.rec
        self.camera, self.servo, self.driver = camera, servo, driver
        self._last_detection_t = -1.0
        self._last_phase: str | None = None
        self._next_tree_t = 0.0
        self._path: list[np.ndarray] = []

    def after_step(self, sim: Simulation) -> None:
        """Log what changed."""
        det = self.camera.latest_detection
        if det is not None and det.t != self._last_detection_t:
            self._last_detection_t = det.t
            self.rec.set_time("sim_time", duration=det.t)
            self._log_detection(det)
        if sim.tick % 100 == 0:
            self.rec.set_time("sim_time", duration=sim.time)
            self._log_base(sim)
        phase = self.driver.phases.current
        if phase != self._last_phase and phase is not None:
            self._last_phase = phase
            self.rec.set_time("sim_time", duration=sim.time)
            self.rec.log("mission/phase", rr.TextLog(phase))
        if sim.time >= self._next_tree_t:
            self._next_tree_t = sim.time + TREE_LOG_PERIOD_S
            self.rec.set_time("sim_time", duration=sim.time)
            snapshot = self.driver.ticker.snapshot()
            self.rec.log("mission/tree", rr.TextDocument(snapshot))

    def _log_detection(self, det: object) -> None:
        visible = bool(getattr(det, "visible", False))
        self.rec.log("mission/visible", rr.Scalars(float(visible)))
        bbox = getattr(det, "bbox", None)
        if visible and bbox is not None:
            u0, v0, u1, v1 = bbox
            self.rec.log("camera/rgb/bbox", rr.Boxes2D(mins=[u0, v0], sizes=[u1 - u0, v1 - v0]))
            self.rec.log("mission/features", rr.Scalars(self.servo.last_features))
        else:
            self.rec.log("camera/rgb/bbox", rr.Clear(recursive=False))
        mask = getattr(det, "mask", None)
        if mask is not None:
            self.rec.log("camera/mask", rr.SegmentationImage((mask[::4, ::4] > 0).astype(np.uint8)))

    def _log_base(self, sim: Simulation) -> None:
        self._path.append(sim.state.base_pos.copy())
        self.rec.log("world/base_path", rr.LineStrips3D([np.array(self._path)]))
