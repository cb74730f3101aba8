"""The eye-in-hand RGB-D camera as a sim handler: it only publishes frames and detections.

Every ``1 / rate_hz`` of sim time the handler copies the world's positions (a
:class:`~sag_app.vision.worker.WorldSnapshot` at ``t_k``) and hands them to its vision worker,
which renders and detects from a private ``MjData`` (the simulation's data is never touched, so
no handler sees kinematics the camera computed). The detection is published at
``t_k + latency``: from that tick on, :attr:`CameraSensor.latest_detection` is what the
controller's visual-servo layer and the behaviour tree read. If the worker has not finished by
then, the sim waits for it: the same scenario and seed give the same trajectory whatever the
machine's speed, with the worker on its own core or inline.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from sag_app.robot.frames import rot_of_quat_xyzw, wrap_quarter, yaw_of
from sag_app.robot.state import RobotState
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.params import CameraParams, VisionWorkerKind
from sag_app.vision.camera_model import RgbdFrame
from sag_app.vision.detector import Detection, DetectorConfig
from sag_app.vision.rgbd_noise import FrameTiming
from sag_app.vision.rgbd_noise_params import CameraNoiseParams
from sag_app.vision.worker import (
    FrameResult,
    InlineWorker,
    ProcessWorker,
    VisionSetup,
    VisionWorker,
    WorldSnapshot,
)


class CameraSensor(Handler):
    """Renders and detects every ``1 / rate_hz``; publishes each result ``latency`` later.

    Args:
        params: camera rate, size, latency and worker kind.
        images_every: also bring back the images of every n-th frame (0: none), for the
            recorder; detections come with every frame.
        detector: detector thresholds (default: the blue target).

    Attributes:
        latest_detection: the last detection published (None before the first).
        latest: the last frame published with its images (None before the first such frame).
        n_frames: frames rendered so far.
        n_roi_only: frames published so far for which only the region of interest was rendered.
        n_probe_only: frames published so far settled by the coarse probe alone.
        render_s, detect_s: the worker's wall time rendering and detecting so far [s].
    """

    def __init__(
        self,
        params: CameraParams,
        images_every: int = 0,
        detector: DetectorConfig | None = None,
        noise: CameraNoiseParams | None = None,
    ) -> None:
        self.params = params
        self.noise = noise
        # frames that never arrive (the camera's frame timing; no drops when ideal)
        self._timing = None if noise is None or noise.ideal else FrameTiming(noise)
        self.n_dropped = 0
        self.images_every = images_every
        self.latest_detection: Detection | None = None
        self.latest: RgbdFrame | None = None
        self.latest_points: DepthPoints | None = None
        self.n_frames = 0
        self.n_roi_only = 0
        self.n_probe_only = 0
        self.render_s = 0.0
        self.detect_s = 0.0
        self._detector = detector
        self._worker: VisionWorker | None = None
        self._early: ProcessWorker | None = None  # see start_early
        self._period_ticks = 1
        self._latency_ticks = 0
        self._due: deque[int] = deque()  # publication ticks of the frames in flight
        # with sensing on: the robot's own base estimate at each frame in flight, which places
        # the detection in the world (the worker's p_w uses the true camera pose); without it
        # the true state, for the depth points only
        self._believed: deque[RobotState] = deque()
        self._sensing = False
        #: what reaches the robot of each result at its publication time [s] (faults, noise
        #: models); None publishes nothing
        self.frame_filter: Callable[[FrameResult, float], FrameResult | None] | None = None

    @property
    def period_s(self) -> float:
        """Frame period [s]."""
        return 1.0 / self.params.rate_hz

    def start_early(self) -> None:
        """Start the worker process now (it imports while the run is being built); it gets
        the model at :meth:`open`. Nothing to do for an inline worker."""
        if self.params.worker is VisionWorkerKind.PROCESS and self._early is None:
            self._early = ProcessWorker()

    def open(self, sim: Simulation) -> None:
        """Start the worker (its GL context lives where it renders)."""
        p = self.params
        self._period_ticks = max(1, round(1.0 / (p.rate_hz * sim.dt)))
        self._latency_ticks = round(p.latency_frames * self._period_ticks)
        self._sensing = sim.sensing is not None
        kind = ProcessWorker if p.worker is VisionWorkerKind.PROCESS else InlineWorker
        points = (p.points_every, p.points_stride, (0.3, p.points_max_range_m))
        setup = VisionSetup(p.width, p.height, self._detector, p.roi_render, self.noise, *points,
                            probe_render=p.probe_render,
                            textured_floor=p.textured_floor)  # fmt: skip
        if kind is ProcessWorker and self._early is not None:
            early, self._early = self._early, None
            self._worker = early.begin(sim.model, setup)
        else:
            self._worker = kind(sim.model, setup)

    def after_step(self, sim: Simulation) -> None:
        """Publish the results that are due, then take a snapshot when a frame is due."""
        if self._worker is None:
            return
        while self._due and self._due[0] <= sim.tick:
            self._due.popleft()
            self._publish(self._worker.result(), sim.time)
        if sim.tick % self._period_ticks != 0:
            return
        self._worker.submit(self._snapshot(sim))
        self._believed.append(sim.state)
        self.n_frames += 1
        self._due.append(sim.tick + self._latency_ticks)
        if self._latency_ticks == 0:
            self._due.popleft()
            self._publish(self._worker.result(), sim.time)

    def close(self, sim: Simulation) -> None:
        """Stop the worker and release its GL context."""
        del sim
        for worker in (self._worker, self._early):
            if worker is not None:
                worker.close()
        self._worker = self._early = None

    def _snapshot(self, sim: Simulation) -> WorldSnapshot:
        d = sim.data
        images = self.images_every > 0 and self.n_frames % self.images_every == 0
        return WorldSnapshot(
            self.n_frames, float(d.time), d.qpos.copy(), d.mocap_pos.copy(), d.mocap_quat.copy(),
            images,
        )  # fmt: skip

    def _publish(self, result: FrameResult, t: float) -> None:
        believed = self._believed.popleft()
        if self._timing is not None and self._timing.fate(result.index).dropped:
            self.n_dropped += 1
            return
        if self.frame_filter is not None:
            filtered = self.frame_filter(result, t)
            if filtered is None:
                return
            result = filtered
        self.render_s += result.render_s
        self.detect_s += result.detect_s
        self.n_roi_only += result.roi_only
        self.n_probe_only += result.probe_only
        detection = result.detection
        if self._sensing:
            detection = _in_believed_world(detection, believed)
        self.latest_detection = detection
        if result.points_b is not None:
            self.latest_points = DepthPoints(detection.t, result.points_b, believed)
        if result.frame is not None:
            self.latest = result.frame


@dataclass(frozen=True, slots=True)
class DepthPoints:
    """A frame's thinned depth as the robot has it.

    Attributes:
        t: the frame's time [s].
        points_b: points in the base frame [m] (N, 3) float32.
        state: the robot's state (its estimate, with sensing) at the frame's time: it places
            the points in the world.
    """

    t: float
    points_b: NDArray[np.float32]
    state: RobotState


def _in_believed_world(detection: Detection, believed: RobotState) -> Detection:
    """The detection placed in the world through the robot's estimate of its base pose.

    The worker measures the object relative to the camera and so relative to the base
    (``p_b``: the arm's joints carry the camera); the world position the robot acts on is that
    point through its own estimated base pose at the frame's time, not the simulator's; the
    blob's lower and upper edges (``z_low_w`` from ``p_low_b``, ``z_top_w`` from ``p_top_b``)
    and its faces' yaw (``face_yaw_w`` from ``face_yaw_b``) too.
    """
    if detection.p_b is None or not np.isfinite(detection.p_b).all():
        return detection
    R_wb = rot_of_quat_xyzw(believed.base_quat_xyzw)

    def height(edge_b: NDArray[np.float64] | None) -> float:  # a blob's edge, the same way
        return float("nan") if edge_b is None else float(believed.base_pos[2] + R_wb[2] @ edge_b)

    p_w = believed.base_pos + R_wb @ detection.p_b
    face_yaw_w = wrap_quarter(detection.face_yaw_b + yaw_of(R_wb))
    return replace(
        detection,
        p_w=p_w,
        z_low_w=height(detection.p_low_b),
        z_top_w=height(detection.p_top_b),
        face_yaw_w=face_yaw_w,
    )
