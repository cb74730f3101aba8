"""Render and detect camera frames from world snapshots, inline or on a worker process.

The sim thread hands a :class:`WorldSnapshot` (the state at the frame's time) to a worker; the
worker renders the eye-in-hand RGB-D frame from its *own* ``MjData`` (so rendering never touches
the simulation's data) and runs the colour detector on it. Two workers share that code
(:class:`VisionCore`):

* :class:`InlineWorker`: in the calling thread, at submission;
* :class:`ProcessWorker`: in a spawned process, so rendering and detection run on another core
  while the simulation goes on. Python threads would not do: the GL calls and the detector's
  Python glue hold the GIL.

Both give bit-identical results for the same snapshots (the same code, the same inputs), and
the sim waits for a result it needs, so a run never depends on the machine's speed.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import signal
import time
import traceback
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection
from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from sag_app.errors import SimulationError
from sag_app.robot.names import CAMERA, TRUNK_BODY
from sag_app.vision.camera_model import RgbdFrame
from sag_app.vision.depth_points import DepthSampler
from sag_app.vision.detector import ColourDetector, Detection, DetectorConfig
from sag_app.vision.renderer import EyeInHandRenderer
from sag_app.vision.rgbd_noise import RgbdNoise
from sag_app.vision.rgbd_noise_params import CameraNoiseParams

__all__ = [
    "FrameResult", "InlineWorker", "ProcessWorker", "VisionCore", "VisionSetup", "VisionWorkerDied",
    "WorldSnapshot",
]  # fmt: skip

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

START_TIMEOUT_S = 60.0  # a worker process that does not answer by then is broken
DEATH_POLL_S = 0.2  # how often a wait for a frame checks that the worker is still alive [s]


class VisionWorkerDied(SimulationError):
    """The vision worker process died during the run (killed, crashed, out of memory)."""

    environmental = True


@dataclass(frozen=True, slots=True)
class WorldSnapshot:
    """What rendering frame ``index`` needs: the world's positions at time ``t``.

    Attributes:
        index: frame number; t: sim time [s]; qpos: (nq,); mocap_pos: (nmocap, 3);
        mocap_quat: (nmocap, 4); images: return the frame's images with the detection.
    """

    index: int
    t: float
    qpos: FloatArray
    mocap_pos: FloatArray
    mocap_quat: FloatArray
    images: bool


@dataclass(frozen=True, slots=True)
class FrameResult:
    """One processed frame: its detection and, when asked for, the frame itself.

    Attributes:
        index: frame number; detection: the detection; frame: the frame with its images, or
        None; render_s, detect_s: wall time the worker spent rendering and detecting [s];
        roi_only: only the detection's region of interest was rendered.
        probe_only: only a coarse probe was rendered, and it showed nothing of the target's
            colour (:attr:`VisionSetup.probe_render`).
        points_b: the frame's thinned depth as points in the base frame [m] (N, 3) float32,
            on the frames that sample it (:attr:`VisionSetup.points_every`), else None.
    """

    index: int
    detection: Detection
    frame: RgbdFrame | None
    render_s: float = 0.0
    detect_s: float = 0.0
    roi_only: bool = False
    points_b: NDArray[np.float32] | None = None
    probe_only: bool = False


@dataclass(frozen=True, slots=True)
class VisionSetup:
    """What a vision core is built from besides the world model.

    Attributes:
        width, height: image size [px]; detector: detector thresholds (None: the blue target);
        roi_render: render just the region of interest when it may settle the detection.
        probe_render: a frame with no region of interest (or whose region did not settle the
            detection) is first rendered at half the resolution; when that shows nothing near
            the target's colour, the whole frame holds no blob, is not rendered, and its
            detection is ``NO_BLOB``.
        textured_floor: draw the floor's texture (False: its mean colour).
        noise: the camera's noise model (None or ``ideal``: the rendered images as they are).
        points_every: every n-th frame is rendered whole and its depth comes back thinned to
            points (:class:`~sag_app.vision.depth_points.DepthSampler`), 0: never;
        points_stride: the thinning's pixel stride; points_range: the depths kept [m].
    """

    width: int
    height: int
    detector: DetectorConfig | None = None
    roi_render: bool = True
    noise: CameraNoiseParams | None = None
    points_every: int = 0
    points_stride: int = 8
    points_range: tuple[float, float] = (0.3, 4.0)
    probe_render: bool = True
    textured_floor: bool = True


#: the coarse probe's resolution divisor (:meth:`EyeInHandRenderer.render_coarse`)
PROBE_FACTOR = 2


class VisionCore:
    """Renders a snapshot in a private ``MjData`` and detects the target in it.

    Detection runs on a region of interest around the previous frame's bounding box when that
    frame saw the target (:meth:`ColourDetector.detect`'s ``roi``), else on the full frame.
    With ``roi_render`` only that region is rendered first; the whole frame is rendered only
    when the region does not settle the detection (or the frame's images are wanted). The
    detection is the same either way: the region's pixels are the whole frame's.
    With ``probe_render``, a frame still unsettled (no region, or its region did not settle
    the detection) is first probed at half the resolution
    (:meth:`ColourDetector.may_show_target`); the whole frame is rendered only when the probe
    shows something of about the target's colour, or when the frame's images or depth points
    are wanted.
    The blob's mask comes back only with the images (a 640 x 480 mask is 300 kB to pickle and
    pipe at 30 Hz; the sim reads only the blob's area and the frame's size).

    Args:
        model: the world model (the same as the simulation's).
        setup: image size, detector thresholds, region-of-interest rendering.
    """

    def __init__(self, model: mujoco.MjModel, setup: VisionSetup) -> None:
        self._model = model
        self._data = mujoco.MjData(model)
        self._renderer = EyeInHandRenderer(model, CAMERA, setup.width, setup.height,
                                           textured_planes=setup.textured_floor)  # fmt: skip
        self._detector = ColourDetector(self._renderer.intrinsics, setup.detector)
        self._roi_render = setup.roi_render
        noise = setup.noise
        self._noise = (
            None if noise is None or noise.ideal else RgbdNoise(noise, setup.width, setup.height)
        )
        self._trunk = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, TRUNK_BODY))
        self._points_every = setup.points_every
        self._sampler = DepthSampler(self._renderer.intrinsics, setup.points_stride,
                                     *setup.points_range)  # fmt: skip
        self._last_bbox: tuple[int, int, int, int] | None = None
        self._last_index = -2
        self._probe = (
            setup.probe_render
            and setup.width % PROBE_FACTOR == 0
            and setup.height % PROBE_FACTOR == 0
            and self._detector.config.kernel_px >= 3
        )

    def process(self, snap: WorldSnapshot) -> FrameResult:
        """Render and detect frame ``snap.index``."""
        d = self._data
        d.time = snap.t
        d.qpos[:] = snap.qpos
        d.mocap_pos[:] = snap.mocap_pos
        d.mocap_quat[:] = snap.mocap_quat
        mark = time.perf_counter()  # the snapshot's kinematics count with the render
        mujoco.mj_kinematics(self._model, d)
        mujoco.mj_camlight(self._model, d)
        fresh = self._last_index == snap.index - 1
        roi = self._last_bbox if fresh else None
        R_wb = d.xmat[self._trunk].reshape(3, 3).copy()
        p_wb = d.xpos[self._trunk].copy()
        det: Detection | None = None
        render_s = detect_s = 0.0
        sample = self._points_every > 0 and snap.index % self._points_every == 0
        if roi is not None and self._roi_render and not snap.images and not sample:
            frame = self._noisy(self._renderer.render(d, self._detector.roi_region(roi)), snap)
            rendered = time.perf_counter()
            det = self._detector.detect_in_roi(frame, roi, R_wb, p_wb)
            done = time.perf_counter()
            render_s, detect_s, mark = rendered - mark, done - rendered, done
            roi = None  # searched: a whole frame's search of it would find the same
        roi_only = det is not None
        probe_only = False
        if det is None and roi is None and self._probe and not snap.images and not sample:
            if self.probe_says_nothing():
                det, probe_only = self._detector.no_blob(snap.t), True
                render_s = time.perf_counter() - mark
        if det is None:
            frame = self._noisy(self._renderer.render(d), snap)
            rendered = time.perf_counter()
            det = self._detector.detect(frame, R_wb, p_wb, roi=roi)
            render_s += rendered - mark
            detect_s += time.perf_counter() - rendered
        self._last_bbox = det.bbox if det.visible else None
        self._last_index = snap.index
        points = self._points_b(frame, R_wb, p_wb) if sample else None
        if not snap.images:  # the mask (W H bytes) only goes back with the images it outlines
            return FrameResult(snap.index, replace(det, mask=None), None, render_s, detect_s,
                               roi_only, points, probe_only)  # fmt: skip
        return FrameResult(snap.index, det, frame, render_s, detect_s, roi_only, points)

    def probe_says_nothing(self) -> bool:
        """The coarse probe of the view in the core's data (its kinematics up to date; the
        camera's mean levels, without noise) holds no pixel near the target's colour: the
        whole frame holds no blob (:meth:`ColourDetector.may_show_target`)."""
        coarse = self._renderer.render_coarse(self._data, PROBE_FACTOR)
        if self._noise is not None:
            coarse = self._noise.mean_rgb(coarse)
        return not self._detector.may_show_target(coarse)

    def _points_b(
        self, frame: RgbdFrame, R_wb: FloatArray, p_wb: FloatArray
    ) -> NDArray[np.float32]:
        """The frame's thinned depth in the base frame [m] (N, 3): relative to the base, as
        the arm's joints carry the camera (the robot places it in the world by its estimate)."""
        p_c = self._sampler.points(frame.depth)
        R_bc = R_wb.T @ frame.R_wc
        t_bc = R_wb.T @ (frame.p_wc - p_wb)
        return (p_c @ R_bc.T.astype(np.float32) + t_bc.astype(np.float32)).astype(np.float32)

    def _noisy(self, frame: RgbdFrame, snap: WorldSnapshot) -> RgbdFrame:
        """The frame as the camera delivers it (noise drawn for frame ``snap.index``)."""
        return frame if self._noise is None else self._noise.frame(frame, snap.index)

    def close(self) -> None:
        """Release the GL context."""
        self._renderer.close()


class VisionWorker(Protocol):
    """Takes snapshots in order and returns their results in the same order."""

    def submit(self, snap: WorldSnapshot) -> None:
        """Start processing a snapshot."""
        ...

    def result(self) -> FrameResult:
        """The oldest unreturned result (waits for it)."""
        ...

    def close(self) -> None:
        """Stop and release everything (idempotent)."""
        ...


class InlineWorker:
    """Processes each snapshot at once, in the calling thread (GL context made here)."""

    def __init__(self, model: mujoco.MjModel, setup: VisionSetup) -> None:
        self._core: VisionCore | None = VisionCore(model, setup)
        self._done: list[FrameResult] = []

    def submit(self, snap: WorldSnapshot) -> None:
        """Render and detect now."""
        assert self._core is not None, "submit() after close()"
        self._done.append(self._core.process(snap))

    def result(self) -> FrameResult:
        """The oldest result."""
        return self._done.pop(0)

    def close(self) -> None:
        """Release the GL context."""
        if self._core is not None:
            self._core.close()
            self._core = None


def _serve(conn: Connection) -> None:
    """The worker process: receive the model, build the core, then answer snapshots until told
    to stop.

    Ctrl-C (and a SIGTERM sent to the process group) reaches the worker too; it ignores both:
    the sim stops it in order (a worker that died first would turn a clean interruption into a
    failed run). A parent that dies closes the pipe, which ends the loop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    core = None
    try:
        first = conn.recv()
        if first is None:  # closed before it was given a model
            return
        model, setup = first
        core = VisionCore(model, setup)
        conn.send(("ready", None))
        while True:
            snap = conn.recv()
            if snap is None:
                return
            conn.send(("ok", core.process(snap)))
    except (EOFError, KeyboardInterrupt):
        return
    except BaseException:  # noqa: BLE001 - reported to the sim, which raises it
        conn.send(("error", traceback.format_exc()))
    finally:
        if core is not None:
            core.close()


def _died_starting() -> str:
    return (
        "vision worker process died while starting (its error, if any, is printed above). If "
        "that is multiprocessing's 'bootstrapping phase' error: a script that starts a run must "
        'do so under `if __name__ == "__main__":`, since the worker is a spawned process, '
        "which imports the script's main module again"
    )


class ProcessWorker:
    """Processes snapshots in a spawned process (its own GL context, its own core).

    Raises:
        SimulationError: the process failed to start or failed on a frame (its traceback in
            the message).
    """

    def __init__(
        self, model: mujoco.MjModel | None = None, setup: VisionSetup | None = None
    ) -> None:
        ctx = mp.get_context("spawn")  # never fork a process that holds threads and GL
        self._conn, child = ctx.Pipe()
        # The model (~1 MB pickled) goes over our pipe once the process runs, not in the
        # process's arguments: multiprocessing writes those into a pipe whose read end it keeps
        # open itself until the write ends, so a child that dies while starting (a script
        # without a __main__ guard) would block that write, and this constructor, for ever.
        self._proc: mp.process.BaseProcess | None = ctx.Process(
            target=_serve, args=(child,), name="sag-vision", daemon=True
        )
        self._proc.start()
        child.close()
        self._in_flight = 0
        self._ready = True  # nothing to await before begin()
        if model is not None:
            self.begin(model, setup or VisionSetup(640, 480))
            self._await_ready()

    def _await_ready(self) -> None:
        if not self._ready:
            self._ready = True
            self._receive("ready", START_TIMEOUT_S)

    def begin(self, model: mujoco.MjModel, setup: VisionSetup) -> ProcessWorker:
        """Send the model; the worker builds its renderer and detector while the caller goes
        on (its readiness is awaited at the first snapshot's result).

        The process starts (and imports) when the worker is made: made early, it does that
        while the caller builds everything else.
        """
        try:
            self._conn.send((model, setup))
        except OSError as exc:  # a broken pipe or a reset connection
            raise SimulationError(_died_starting()) from exc
        self._ready = False
        return self

    @property
    def pid(self) -> int | None:
        """The worker process's id (None once closed)."""
        return None if self._proc is None else self._proc.pid

    def submit(self, snap: WorldSnapshot) -> None:
        """Send a snapshot to the worker.

        Raises:
            VisionWorkerDied: the process is gone (killed, crashed, out of memory).
        """
        try:
            self._conn.send(snap)
        except OSError as exc:  # a broken pipe or a reset connection
            raise VisionWorkerDied(self._death()) from exc
        self._in_flight += 1

    def result(self) -> FrameResult:
        """Wait for the oldest result.

        Raises:
            VisionWorkerDied: the process died before answering (seen at once: its end of the
                pipe closes with it, and its liveness is checked every ``DEATH_POLL_S``).
        """
        self._await_ready()
        self._in_flight -= 1
        out = self._receive("ok", None)
        assert isinstance(out, FrameResult)
        return out

    def _receive(self, expected: str, timeout: float | None) -> object:
        waited = 0.0
        while not self._conn.poll(DEATH_POLL_S):  # a dead child is EOF; is_alive is a backstop
            waited += DEATH_POLL_S
            if self._proc is not None and not self._proc.is_alive():
                break
            if timeout is not None and waited >= timeout:
                raise SimulationError(f"vision worker did not start within {timeout:.0f} s")
        try:
            kind, payload = self._conn.recv()
        except (EOFError, OSError) as exc:  # OSError: killed halfway through writing a message
            if expected == "ready":
                raise SimulationError(_died_starting()) from exc
            raise VisionWorkerDied(self._death()) from exc
        if kind != expected:
            raise SimulationError(f"vision worker failed:\n{payload}")
        return payload

    def _death(self) -> str:
        """What is known of the worker's end: its exit code or the signal that killed it."""
        proc = self._proc
        if proc is not None:
            proc.join(timeout=1.0)
        code = None if proc is None else proc.exitcode
        if code is not None and code < 0:
            how = f"killed by {signal.Signals(-code).name}"
        else:
            how = "still running" if code is None else f"exit code {code}"
        pid = None if proc is None else proc.pid
        return f"vision worker process (pid {pid}) died mid-run ({how}): no camera frames"

    def close(self) -> None:
        """Ask the process to stop; terminate it if it does not."""
        if self._proc is None:
            return
        proc, self._proc = self._proc, None
        unread = self._in_flight + (0 if self._ready else 1)  # the results, its "ready"
        while unread > 0 and proc.is_alive() and self._conn.poll(5.0):
            self._conn.recv()  # drain: a worker blocked on a full pipe would never stop
            unread -= 1
        self._in_flight = 0
        try:
            self._conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        proc.join(timeout=5.0)
        if proc.is_alive():
            log.warning("vision worker did not stop; killing it")
            proc.kill()  # it ignores SIGTERM
            proc.join(timeout=5.0)
        self._conn.close()
