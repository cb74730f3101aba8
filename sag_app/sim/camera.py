"""The eye-in-hand RGB-D camera as a sim handler: renders at its rate, keeps the latest frame."""

from __future__ import annotations

import logging

import mujoco

from sag_app.robot.names import CAMERA
from sag_app.scenario import CameraParams
from sag_app.sim.loop import Handler, Simulation
from sag_app.vision.camera_model import RgbdFrame
from sag_app.vision.renderer import EyeInHandRenderer

log = logging.getLogger(__name__)


class CameraSensor(Handler):
    """Renders the eye-in-hand camera every ``1 / rate_hz`` of sim time (shadows off).

    The GL context is created in :meth:`open`, i.e. on the sim thread that renders. Kinematics
    are brought up to date before rendering, so a frame's image and pose belong to ``frame.t``.
    """

    def __init__(self, params: CameraParams) -> None:
        self.params = params
        self.latest: RgbdFrame | None = None
        self.n_frames = 0
        self._renderer: EyeInHandRenderer | None = None
        self._period_ticks = 1

    def open(self, sim: Simulation) -> None:
        """Create the renderer on the sim thread."""
        self._renderer = EyeInHandRenderer(sim.model, CAMERA, self.params.width, self.params.height)
        self._period_ticks = max(1, round(1.0 / (self.params.rate_hz * sim.dt)))

    def after_step(self, sim: Simulation) -> None:
        """Render when due."""
        if self._renderer is None or sim.tick % self._period_ticks != 0:
            return
        mujoco.mj_kinematics(sim.model, sim.data)
        mujoco.mj_camlight(sim.model, sim.data)
        self.latest = self._renderer.render(sim.data)
        self.n_frames += 1

    def close(self, sim: Simulation) -> None:
        """Release the GL context."""
        del sim
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
