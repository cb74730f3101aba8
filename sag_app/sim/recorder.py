"""What a run leaves behind: the state hash (every tick) and the rerun recording (decimated,
written by its own process, :mod:`sag_app.sim.record_writer`).

The recording holds the 3D scene (:mod:`sag_app.sim.scene3d`), per-body poses, foot contacts
with their ground-reaction forces, the eye-in-hand camera as a pinhole with its images, the
wrist point and its reference, the base path, joint torques with per-joint names, and a default
layout (:mod:`sag_app.sim.blueprint`). Entity paths are the constants below.
"""

from __future__ import annotations

import hashlib
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sag_app.robot.frames import h_to_world, wrap_angle, yaw_of_quat_xyzw
from sag_app.robot.names import CMD_ARM, CMD_LEGS
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.params import RecordParams
from sag_app.sim.record_writer import (
    JOBS_PER_PUT,
    ROWS_PER_CHUNK,
    TIMELINE,
    Block,
    RecordWriter,
    Sink,
    StreamSpec,
)  # fmt: skip
from sag_app.sim.scene3d import (
    BodyPoses,
    contact_force_w,
    log_static_scene,
    moving_bodies,
)  # fmt: skip
from sag_app.sim.state_hash import StateHasher  # noqa: F401 - where it used to be
from sag_app.vision.camera_model import Intrinsics, RgbdFrame

log = logging.getLogger(__name__)

IMAGE = "world/camera/image"  # the pinhole; its children are the images and overlays
RGB, MASK, BBOX = f"{IMAGE}/rgb", f"{IMAGE}/mask_outline", f"{IMAGE}/bbox"
DEPTH = "camera/depth"  # quarter resolution: not under the full-resolution pinhole
CONTACTS, GRF = "world/contacts/points", "world/contacts/grf"
WRIST, BASE_PATH = "world/wrist", "world/base_path"
TORQUE_LEGS, TORQUE_ARM = "torques/legs", "torques/arm"
BASE_HEIGHT = "base/height_m"
#: the robot's estimate against the truth (with sensing on): base position error x, y, z [m],
#: yaw error [deg], and the estimated and true base height [m]
ESTIMATE_ERROR, ESTIMATE_HEIGHT = "estimate/base_error", "estimate/base_height_m"
PATH_PERIOD_S = 0.1  # a base path point every [s]
PATH_SEGMENT_PTS = 20  # points per base-path segment entity (the path grows segment by segment)
WRITER_CLOSE_TIMEOUT_S = 60.0  # how long the end of a run waits for the recorder process [s]
VIEWER_ROWS_PER_CHUNK = 10  # a live viewer gets the buffered rows this often
GRF_M_PER_N = 0.002  # ground-reaction-force arrow length per newton [m/N]
ImageHook = Callable[[float], None]  # called with the image's time right after it is logged


def recording_id(name: str, seed: int, config: str) -> str:
    """A recording id unique per run: ``<scenario>-s<seed>-<8 hex>``.

    The hex digits hash the scenario's configuration and the wall clock, so two runs never
    merge in one viewer (and the id says which scenario and seed it is).
    """
    digest = hashlib.sha256(f"{config}{time.time_ns()}".encode()).hexdigest()[:8]
    return f"{name}-s{seed}-{digest}"


#: the leg entries of the command vector, FL..RR x (HAA, HFE, KFE)
LEG_COMMANDS = np.array([i for leg in CMD_LEGS for i in leg], dtype=np.intp)
ARM_COMMANDS = np.array(CMD_ARM, dtype=np.intp)


class RerunRecorder(Handler):
    """Logs the 3D world, torques and the eye-in-hand camera to ``run.rrd``.

    Body poses and scalars are logged at ``state_rate_hz``; foot contacts, their force arrows
    and the wrist points at ``marker_rate_hz``; the camera at
    ``camera_rate_hz`` as JPEG colour plus a quarter-resolution depth image in millimetres
    (16-bit PNG). The sim thread only copies what it logs out of ``MjData`` and hands it to
    :attr:`writer`, whose process builds and writes the recording (:class:`RecordingSink`;
    the trajectory does not depend on recording).

    Args:
        path: the ``.rrd`` file.
        params: rates and JPEG quality.
        camera: the eye-in-hand sensor, if any.
        recording_id: see :func:`recording_id`.
        blueprint: makes the default layout sent with the recording.
        spawn: also stream to a spawned rerun viewer.
    """

    def __init__(
        self,
        path: Path,
        params: RecordParams,
        camera: CameraSensor | None,
        recording_id: str,
        blueprint: Callable[[], rrb.Blueprint] | None = None,
        spawn: bool = False,
    ) -> None:
        self.path = path
        self.incomplete: str | None = None  # why the file is not whole, once closed
        self.params = params
        self.camera = camera
        spec = StreamSpec(path, recording_id, blueprint, spawn)
        # a live viewer gets the buffered rows often
        self.writer = (
            RecordWriter(spec, rows_per_chunk=VIEWER_ROWS_PER_CHUNK, jobs_per_put=1)
            if spawn
            else RecordWriter(spec, rows_per_chunk=ROWS_PER_CHUNK, jobs_per_put=JOBS_PER_PUT)
        )
        self.on_image: list[ImageHook] = []
        self.last_image_t: float | None = None
        self._state_every = 1
        self._marker_every = 1
        self._next_camera_t = 0.0
        self._next_path_t = 0.0
        self._bodies = np.zeros(0, dtype=np.intp)
        self._feet: frozenset[int] = frozenset()
        self._out: RecordingSink | None = None
        self._states: Block | None = None
        self._estimates: Block | None = None

    def open(self, sim: Simulation) -> None:
        """Log the static scene and the series names, start the writer process."""
        self._feet = frozenset(int(g) for g in sim.robot.index.foot_geoms)
        self._state_every = max(1, round(1.0 / (self.params.state_rate_hz * sim.dt)))
        self._marker_every = max(1, round(1.0 / (self.params.marker_rate_hz * sim.dt)))
        self._bodies = np.asarray(moving_bodies(sim.model), dtype=np.intp)
        w = self.writer
        poses = w.sink(BodyPoses.of(sim.model, w.rows_per_chunk))
        out = self._out = w.sink(RecordingSink(w, poses, self.params.jpeg_quality))
        w.submit(out.write_scene, sim.model)
        act = mujoco.mjtObj.mjOBJ_ACTUATOR
        idx = sim.robot.index.actuators
        names = [mujoco.mj_id2name(sim.model, act, int(a)) or f"act{a}" for a in idx]
        w.submit(out.write_series_names, names)
        nb, nl, na = len(self._bodies), len(LEG_COMMANDS), len(ARM_COMMANDS)
        self._states = w.block(out.write_states, pos=(nb, 3), quat=(nb, 4), legs=(nl,),
                               arm=(na,), height=())  # fmt: skip
        if sim.sensing is not None:
            self._estimates = w.block(out.write_estimates, err=(4,), heights=(2,))
        w.start()

    def after_step(self, sim: Simulation) -> None:
        """Hand the decimated state and, when due, the latest camera frame to the writer."""
        if sim.tick % self._state_every == 0:
            self._take_state(sim)
        if sim.tick % self._marker_every == 0:
            self._take_markers(sim)
        if self.camera is not None and sim.time >= self._next_camera_t:
            frame = self.camera.latest
            if frame is not None and frame.t != self.last_image_t:
                assert self._out is not None
                # encoded here (C code, outside the interpreter lock): ~60 kB to hand over,
                # not the 2.2 MB of the raw images
                self.writer.submit(self._out.write_camera, encode_frame(frame,
                                   self.params.jpeg_quality))  # fmt: skip
                self.last_image_t = frame.t
                self._next_camera_t = sim.time + 1.0 / self.params.camera_rate_hz
                for hook in self.on_image:
                    hook(frame.t)

    def close(self, sim: Simulation) -> None:
        """Let the writer finish, flush and close the file (closing writes the footer
        ``rerun rrd verify`` checks), also when the writer failed or timed out."""
        del sim
        try:
            self.writer.close(WRITER_CLOSE_TIMEOUT_S)
        finally:
            self.incomplete = self.writer.incomplete
            if self.incomplete is not None:
                log.error("%s: a full disk or a file-size limit?", self.incomplete)

    def _take_state(self, sim: Simulation) -> None:
        """Copies of the poses, torques and base height (sim thread)."""
        assert self._states is not None and self._out is not None
        data, cmd, p_base = sim.data, sim.command, sim.truth.base_pos
        t, bodies = sim.time, self._bodies
        legs, arm = cmd[LEG_COMMANDS], cmd[ARM_COMMANDS]
        self._states.add(t, pos=data.xpos[bodies], quat=data.xquat[bodies], legs=legs, arm=arm,
                         height=p_base[2])  # fmt: skip
        if t >= self._next_path_t:
            self._next_path_t = t + PATH_PERIOD_S
            self.writer.submit(self._out.write_path, t, np.array(p_base, dtype=np.float32))
        if self._estimates is not None:
            est, true = sim.state, sim.truth
            yaw_err = wrap_angle(
                yaw_of_quat_xyzw(est.base_quat_xyzw) - yaw_of_quat_xyzw(true.base_quat_xyzw)
            )
            err = (*(est.base_pos - true.base_pos), math.degrees(yaw_err))
            self._estimates.add(t, err=err, heights=(est.base_pos[2], true.base_pos[2]))

    def _take_markers(self, sim: Simulation) -> None:
        """Copies of the foot contacts with their forces and of the wrist points (sim thread),
        as Python floats (a few small numpy arrays would cost ~15 us each to pickle)."""
        assert self._out is not None
        feet, data = self._feet, sim.data
        pts, forces = [], []
        for i, (g1, g2) in enumerate(sim.contact_pairs):
            if g1 in feet or g2 in feet:
                f = contact_force_w(sim.model, data, i)  # on g2
                pts.append(data.contact.pos[i].tolist())
                forces.append((f if g2 in feet else -f).tolist())
        state = sim.truth
        p_wr = data.site_xpos[sim.robot.index.site_wr].tolist()
        base = (state.base_pos.tolist(), state.base_quat_xyzw.tolist())
        self.writer.submit(self._out.write_markers, sim.time, pts, forces, p_wr,
                           np.asarray(sim.refs.arm.p_wr_h).tolist(), base)  # fmt: skip


class RecordingSink(Sink):
    """The recorder's writer side: the scene, poses, torques, markers and the camera images.

    Args:
        writer: the writer its buffers belong to.
        poses: the body poses' buffer (registered with ``writer``).
        jpeg_quality: of the colour images.
    """

    def __init__(self, writer: RecordWriter, poses: BodyPoses, jpeg_quality: int) -> None:
        self.poses = poses
        self.jpeg_quality = jpeg_quality
        self._path_pts: list[np.ndarray] = []
        self._pinhole_logged = False
        self._torque_legs = writer.rows(TORQUE_LEGS, rr.Scalars)
        self._torque_arm = writer.rows(TORQUE_ARM, rr.Scalars)
        self._height = writer.rows(BASE_HEIGHT, rr.Scalars)
        self._est_error = writer.rows(ESTIMATE_ERROR, rr.Scalars)
        self._est_height = writer.rows(ESTIMATE_HEIGHT, rr.Scalars)
        self._contacts = writer.rows(CONTACTS, rr.Points3D, radii=[0.02], colors=[[255, 140, 0]])
        self._grf = writer.rows(GRF, rr.Arrows3D, colors=[[255, 60, 0]])
        wrist_colours = [[0, 200, 255], [255, 0, 200]]
        self._wrist = writer.rows(
            WRIST, rr.Points3D, radii=[0.025, 0.02], colors=wrist_colours, labels=["WR", "WR ref"]
        )

    def write_scene(self, model: mujoco.MjModel) -> None:
        """Every visible geom and the world-welded bodies' poses (static)."""
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)  # welded to the world: posed by the model alone
        n = log_static_scene(self.rec, model, data)
        log.debug("recorded %d geoms", n)

    def write_series_names(self, names: list[str]) -> None:
        """Per-joint legends of the torque plots (actuator names in command order)."""
        legs = [names[i] for leg in CMD_LEGS for i in leg]
        arm = [names[i] for i in CMD_ARM]
        self.rec.log(TORQUE_LEGS, rr.SeriesLines(names=legs), static=True)
        self.rec.log(TORQUE_ARM, rr.SeriesLines(names=arm), static=True)
        self.rec.log(ESTIMATE_ERROR, rr.SeriesLines(names=["x", "y", "z", "yaw [deg]"]),
                     static=True)  # fmt: skip
        self.rec.log(ESTIMATE_HEIGHT, rr.SeriesLines(names=["estimate", "truth"]), static=True)

    def write_estimates(self, t: np.ndarray, err: np.ndarray, heights: np.ndarray) -> None:
        """The estimate's errors (k, 4) and the two heights (k, 2) at ``t`` (k,) [s]."""
        for i, ti in enumerate(t.tolist()):
            self._est_error.add(ti, scalars=err[i])
            self._est_height.add(ti, scalars=heights[i])

    def write_states(
        self, t: np.ndarray, pos: np.ndarray, quat: np.ndarray, legs: np.ndarray,
        arm: np.ndarray, height: np.ndarray,
    ) -> None:  # fmt: skip
        """Body poses (k, nb, 3|4), torques (k, 12|7) and base heights (k,) at ``t`` (k,) [s]."""
        for i, ti in enumerate(t.tolist()):
            self.poses.add(ti, pos[i], quat[i])
            self._torque_legs.add(ti, scalars=legs[i])
            self._torque_arm.add(ti, scalars=arm[i])
            self._height.add(ti, scalars=height[i : i + 1])

    def write_path(self, t: float, p_base: np.ndarray) -> None:
        """A base path point at ``t`` [s]."""
        self.rec.set_time(TIMELINE, duration=t)
        self._log_path(p_base)

    def write_markers(
        self, t: float, pts: list[list[float]], forces: list[list[float]], p_wr: list[float],
        p_wr_h_ref: list[float], base: tuple[list[float], list[float]],
    ) -> None:  # fmt: skip
        """Foot contacts with their force arrows [m, N] and the wrist point with its reference
        (in the Horizontal Frame) [m]; the base position [m] and quaternion xyzw."""
        points = np.reshape(np.array(pts, dtype=float), (-1, 3))
        self._contacts.add(t, positions=points)
        vectors = np.reshape(np.array(forces, dtype=float), (-1, 3)) * GRF_M_PER_N
        self._grf.add(t, origins=points, vectors=vectors)
        p_base, quat_xyzw = np.array(base[0]), np.array(base[1])
        p_ref = h_to_world(np.array(p_wr_h_ref), p_base, yaw_of_quat_xyzw(quat_xyzw))
        self._wrist.add(t, positions=np.array([p_wr, p_ref]))

    def _log_path(self, p_base: np.ndarray) -> None:
        """Grow the base path: only the current segment entity is re-logged (bounded size)."""
        self._path_pts.append(np.array(p_base, dtype=np.float32))
        k = (len(self._path_pts) - 1) // PATH_SEGMENT_PTS
        seg = self._path_pts[max(0, k * PATH_SEGMENT_PTS - 1) :]
        self.rec.log(
            f"{BASE_PATH}/{k:04d}",
            rr.LineStrips3D([np.array(seg)], radii=0.01, colors=[40, 120, 255]),
        )

    def write_camera(self, frame: EncodedFrame) -> None:
        """The frame: the pinhole (once), the camera pose, JPEG colour and PNG depth."""
        self.rec.set_time(TIMELINE, duration=frame.t)
        if not self._pinhole_logged:
            self.rec.log(IMAGE, _pinhole(frame.intrinsics), static=True)
            self._pinhole_logged = True
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(frame.R_wc).reshape(9))
        self.rec.log(
            "world/camera",
            rr.Transform3D(
                translation=frame.p_wc, quaternion=rr.Quaternion(xyzw=[*quat[1:], quat[0]])
            ),
        )
        if frame.jpeg is not None:
            self.rec.log(RGB, rr.EncodedImage(contents=frame.jpeg, media_type="image/jpeg"))
        if frame.depth_png is not None:
            self.rec.log(
                DEPTH, rr.EncodedDepthImage(frame.depth_png, media_type="image/png", meter=1000.0)
            )


@dataclass(frozen=True, slots=True)
class EncodedFrame:
    """A camera frame as the recording keeps it: JPEG colour, quarter-resolution PNG depth in
    millimetres (16 bit, lossless), the intrinsics and the camera pose (``p_wc`` [m], ``R_wc``)
    at the frame's time ``t`` [s]; an image that failed to encode is None."""

    t: float
    intrinsics: Intrinsics
    p_wc: np.ndarray
    R_wc: np.ndarray
    jpeg: bytes | None
    depth_png: bytes | None


def encode_frame(frame: RgbdFrame, jpeg_quality: int) -> EncodedFrame:
    """The frame's images encoded for the recording."""
    ok, jpeg = cv2.imencode(".jpg", frame.rgb[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
    depth_mm = np.clip(frame.depth[::4, ::4] * 1000.0, 0, 65535).astype(np.uint16)
    ok_png, png = cv2.imencode(".png", depth_mm)  # lossless, a few times smaller than raw
    rgb, depth = (jpeg.tobytes() if ok else None), (png.tobytes() if ok_png else None)
    return EncodedFrame(frame.t, frame.intrinsics, np.array(frame.p_wc), np.array(frame.R_wc),
                        rgb, depth)  # fmt: skip


def _pinhole(k: Intrinsics) -> Any:
    return rr.Pinhole(
        focal_length=[k.fx, k.fy],
        principal_point=[k.cx, k.cy],
        width=k.width,
        height=k.height,
        camera_xyz=rr.ViewCoordinates.RDF,
        image_plane_distance=0.3,
    )
