"""The visual servo's signals in the recording: features, wrist velocity, push windows, overlays.

The servo and the detections are read only through a :class:`ServoFeed` (two callables), so
where they live can change without touching the logging.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np
import rerun as rr

from sag_app.control.visual_servo import ServoSample, VisualServo
from sag_app.robot.frames import yaw_of_quat_xyzw
from sag_app.sim.blueprint import SERVO_FEATURES, SERVO_PUSH, SERVO_VISIBLE, SERVO_WRIST_V
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.record_writer import TIMELINE, Block, RecordWriter, Sink
from sag_app.sim.recorder import BBOX, MASK, RerunRecorder
from sag_app.vision.detector import Detection

WRIST_V_PERIOD_S = 0.01  # wrist velocity logging period [s]


@dataclass(frozen=True)
class ServoFeed:
    """Where the logging reads the servo.

    Attributes:
        samples: the servo's processed frames, in time order.
        detection: the latest detection (None before the first frame).
    """

    samples: Callable[[], Sequence[ServoSample]]
    detection: Callable[[], Detection | None]

    @classmethod
    def of(cls, servo: VisualServo, camera: CameraSensor) -> ServoFeed:
        """The servo layer's samples and the camera's latest published detection."""
        return cls(lambda: servo.samples, lambda: camera.latest_detection)


def wrist_velocity_h(sim: Simulation) -> np.ndarray:
    """Measured WR velocity in the Horizontal Frame [m/s] (3,) (reads ``cvel``, writes nothing)."""
    v6 = np.zeros(6)
    site = sim.robot.index.site_wr
    mujoco.mj_objectVelocity(sim.model, sim.data, mujoco.mjtObj.mjOBJ_SITE, site, v6, 0)
    yaw = yaw_of_quat_xyzw(sim.truth.base_quat_xyzw)
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy, vz = v6[3:]
    return np.array([c * vx + s * vy, -s * vx + c * vy, vz])


def mask_outline(mask: np.ndarray) -> list[np.ndarray]:
    """The outer contours of a binary mask as closed pixel polylines (a few hundred bytes per
    image where the mask itself would cost ~300 kB) [px]."""
    contours, _ = cv2.findContours(
        (mask > 0).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE
    )
    return [np.vstack([c[:, 0, :], c[:1, 0, :]]).astype(np.float32) for c in contours]


class ServoSignals(Handler):
    """Logs features, WR velocity, push windows, and the detection overlay of each logged image.

    The sim thread reads the servo, the detection and ``MjData`` and hands copies to the
    recorder's writer (:class:`ServoSink` writes them).

    Args:
        recorder: the run's recorder.
        feed: the servo's samples and detections.
        windows: push windows ``(t_start, t_end)`` [s].
    """

    def __init__(
        self,
        recorder: RerunRecorder,
        feed: ServoFeed,
        windows: Sequence[tuple[float, float]] = (),
    ) -> None:
        self.feed, self.windows = feed, list(windows)
        self.writer = recorder.writer
        self._n_samples = 0
        self._every = 1
        self._pushing: bool | None = None
        self._servo_out = self.writer.sink(ServoSink(self.writer))
        self._wrist: Block | None = None
        recorder.on_image.append(self._log_overlay)

    def open(self, sim: Simulation) -> None:
        """Name the series."""
        self._every = max(1, round(WRIST_V_PERIOD_S / sim.dt))
        self.writer.submit(self._servo_out.write_names)
        self._wrist = self.writer.block(self._servo_out.write_wrist, v_h=(3,))

    def after_step(self, sim: Simulation) -> None:
        """Hand over new samples (at their frame time) and the wrist velocity."""
        samples = self.feed.samples()
        out = self._servo_out
        if len(samples) != self._n_samples:
            for sample in samples[self._n_samples :]:
                e_xy = np.array(sample.e[:2], dtype=float)
                self.writer.submit(out.write_sample, sample.t, e_xy, float(sample.visible))
            self._n_samples = len(samples)
        if sim.tick % self._every:
            return
        pushing = any(a <= sim.time < b for a, b in self.windows)
        changed = pushing != self._pushing and bool(self.windows)
        if changed:
            self._pushing = pushing
        push = float(pushing) if changed else None
        assert self._wrist is not None
        self._wrist.add(sim.time, v_h=wrist_velocity_h(sim))
        if push is not None:
            self.writer.submit(out.write_push, sim.time, push)

    def _log_overlay(self, t: float) -> None:
        """Hand over the bbox and mask of the detection of the image at ``t`` (sim thread)."""
        det = self.feed.detection()
        if det is None or det.t != t:
            return
        bbox = det.bbox if det.visible else None
        # its outline, not the 300 kB mask, is handed over
        outline = None if det.mask is None else mask_outline(det.mask)
        self.writer.submit(self._servo_out.write_overlay, t, bbox, outline)


class ServoSink(Sink):
    """The servo signals' writer side.

    Args:
        writer: the writer its buffers belong to.
    """

    def __init__(self, writer: RecordWriter) -> None:
        self._features = writer.rows(SERVO_FEATURES, rr.Scalars)
        self._visible = writer.rows(SERVO_VISIBLE, rr.Scalars)
        self._wrist_v = writer.rows(SERVO_WRIST_V, rr.Scalars)

    def write_names(self) -> None:
        """The series' legends."""
        self.rec.log(SERVO_FEATURES, rr.SeriesLines(names=["x", "y"]), static=True)
        self.rec.log(SERVO_WRIST_V, rr.SeriesLines(names=["vx", "vy", "vz"]), static=True)

    def write_sample(self, t: float, e_xy: np.ndarray, visible: float) -> None:
        """A servo sample's feature error and visibility at its frame's time ``t`` [s]."""
        self._features.add(t, scalars=e_xy)
        self._visible.add(t, scalars=np.array([visible]))

    def write_wrist(self, t: np.ndarray, v_h: np.ndarray) -> None:
        """The wrist velocities (k, 3) [m/s] at ``t`` (k,) [s]."""
        for i, ti in enumerate(t.tolist()):
            self._wrist_v.add(ti, scalars=v_h[i])

    def write_push(self, t: float, push: float) -> None:
        """The push flag at ``t`` [s], where it changed."""
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log(SERVO_PUSH, rr.Scalars(push))

    def write_overlay(
        self, t: float, bbox: tuple[int, int, int, int] | None, outline: list[np.ndarray] | None
    ) -> None:
        """The detection's bbox (or its clearing) and mask outline (:func:`mask_outline`) over
        the image at ``t``."""
        self.rec.set_time(TIMELINE, duration=t)
        if bbox is not None:
            u0, v0, u1, v1 = bbox
            self.rec.log(
                BBOX,
                rr.Boxes2D(mins=[u0, v0], sizes=[u1 - u0 + 1, v1 - v0 + 1], colors=[0, 255, 0]),
            )
        else:
            self.rec.log(BBOX, rr.Clear(recursive=False))
        if outline is not None:
            self.rec.log(MASK, rr.LineStrips2D(outline, colors=[255, 0, 255]))
