"""What a run leaves behind: the state hash (every tick) and the rerun recording (decimated)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np
import rerun as rr

from sag_app.robot.names import CMD_ARM, CMD_LEGS, LEGS
from sag_app.scenario import RecordParams
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Handler, Simulation


class StateHasher(Handler):
    """sha256 of the whole ``qpos``/``qvel`` trajectory, updated after every step.

    Two runs with the same scenario and seed must give the same :attr:`hexdigest`.
    """

    def __init__(self) -> None:
        self._sha = hashlib.sha256()

    def after_step(self, sim: Simulation) -> None:
        """Fold this tick's state into the hash."""
        self._sha.update(sim.data.qpos.tobytes())
        self._sha.update(sim.data.qvel.tobytes())

    @property
    def hexdigest(self) -> str:
        """Hash of everything folded so far."""
        return self._sha.hexdigest()


class RerunRecorder(Handler):
    """Logs base pose, joint torques and the eye-in-hand camera to ``run.rrd``.

    Scalars and poses are logged at ``state_rate_hz``, the camera at ``camera_rate_hz`` as JPEG
    colour plus a quarter-resolution depth image in millimetres, which keeps a two-minute run to
    tens of MB.
    """

    def __init__(
        self,
        path: Path,
        params: RecordParams,
        camera: CameraSensor | None,
        recording_id: str,
    ) -> None:
        self.path = path
        self.params = params
        self.camera = camera
        self.rec = rr.RecordingStream("sag", recording_id=recording_id)
        self._state_every = 1
        self._next_camera_t = 0.0
        self._last_frame_t = -1.0

    def open(self, sim: Simulation) -> None:
        """Open the file and log the static scene description."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec.save(str(self.path))
        self._state_every = max(1, round(1.0 / (self.params.state_rate_hz * sim.dt)))
        self.rec.log("world/origin", rr.Transform3D(translation=[0.0, 0.0, 0.0]), static=True)

    def after_step(self, sim: Simulation) -> None:
        """Log the decimated state and, when due, the latest camera frame."""
        if sim.tick % self._state_every == 0:
            self.rec.set_time("sim_time", duration=sim.time)
            self._log_state(sim)
        if self.camera is not None and sim.time >= self._next_camera_t:
            frame = self.camera.latest
            if frame is not None and frame.t != self._last_frame_t:
                self.rec.set_time("sim_time", duration=frame.t)
                self._log_camera(frame.rgb, frame.depth)
                self._last_frame_t = frame.t
                self._next_camera_t = sim.time + 1.0 / self.params.camera_rate_hz

    def close(self, sim: Simulation) -> None:
        """Flush and close the file (closing writes the footer ``rerun rrd verify`` checks)."""
        del sim
        self.rec.flush()
        self.rec.disconnect()

    def _log_state(self, sim: Simulation) -> None:
        state = sim.state
        self.rec.log(
            "world/robot/base",
            rr.Transform3D(
                translation=state.base_pos, quaternion=rr.Quaternion(xyzw=state.base_quat_xyzw)
            ),
        )
        cmd = sim.command
        for leg_i, leg in enumerate(LEGS):
            self.rec.log(f"torques/legs/{leg}", rr.Scalars(cmd[list(CMD_LEGS[leg_i])]))
        self.rec.log("torques/arm", rr.Scalars(cmd[list(CMD_ARM)]))
        self.rec.log("base/height_m", rr.Scalars(state.base_pos[2]))

    def _log_camera(self, rgb: np.ndarray, depth: np.ndarray) -> None:
        ok, jpeg = cv2.imencode(
            ".jpg", rgb[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, self.params.jpeg_quality]
        )
        if ok:
            self.rec.log(
                "camera/rgb", rr.EncodedImage(contents=jpeg.tobytes(), media_type="image/jpeg")
            )
        depth_mm = np.clip(depth[::4, ::4] * 1000.0, 0, 65535).astype(np.uint16)
        self.rec.log("camera/depth", rr.DepthImage(depth_mm, meter=1000.0))
