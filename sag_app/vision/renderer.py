"""Off-screen RGB-D rendering of the eye-in-hand camera with ``mujoco.Renderer``.

Headless GL: MuJoCo chooses its OpenGL backend once, when ``mujoco`` is first imported, from the
``MUJOCO_GL`` environment variable. This module sets ``MUJOCO_GL=egl`` if it is unset *before*
importing ``mujoco``; that only takes effect if nothing imported ``mujoco`` earlier. Entry points
that import the simulator first (the CLI, tests) should therefore set ``MUJOCO_GL`` themselves,
or import this module first. An explicit value (``osmesa``, ``glfw``) is always respected.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from sag_app.errors import ConfigError  # noqa: E402
from sag_app.vision.camera_model import (  # noqa: E402
    Intrinsics,
    RgbdFrame,
    camera_id,
    optical_pose_from_mujoco,
)


class EyeInHandRenderer:
    """Renders RGB and metric depth from one MuJoCo camera, shadows and reflections off.

    Each :meth:`render` makes two GL passes (colour, then depth) from the same scene update.
    MuJoCo's renderer converts the depth buffer to z-distance in metres using the model's
    ``znear``/``zfar`` (relative to ``stat.extent``); pixels seeing nothing hold the far plane.

    Args:
        model: the MuJoCo model; its ``<visual><global offwidth offheight>`` must be at least
            the requested size.
        camera_name: name of the camera (``sag_app.robot.names.CAMERA`` for the robot).
        width: image width [px].
        height: image height [px].

    Raises:
        ModelError: unknown camera.
        ConfigError: the image is larger than the model's off-screen buffer.
    """

    def __init__(self, model: mujoco.MjModel, camera_name: str, width: int, height: int) -> None:
        off_w, off_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
        if width > off_w or height > off_h:
            raise ConfigError(
                f"render size {width}x{height} exceeds the model's off-screen buffer "
                f"{off_w}x{off_h}; raise <visual><global offwidth/offheight> in the MJCF"
            )
        self._cam_id = camera_id(model, camera_name)
        self.intrinsics = Intrinsics.from_mujoco(model, camera_name, width, height)
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False

    def render(self, data: mujoco.MjData) -> RgbdFrame:
        """Render the current state of ``data`` (kinematics must be up to date).

        The camera pose is read from ``data.cam_xpos`` / ``data.cam_xmat``, the same quantities
        the scene is built from, so image and pose are consistent.

        Returns:
            A fresh :class:`RgbdFrame` (its arrays are read-only and not reused).
        """
        r = self._renderer
        r.update_scene(data, camera=self._cam_id)
        r.disable_depth_rendering()
        rgb = r.render()
        r.enable_depth_rendering()
        depth = r.render()
        r.disable_depth_rendering()
        rgb.flags.writeable = False
        depth.flags.writeable = False
        cam = self._cam_id
        p_wc, R_wc = optical_pose_from_mujoco(data.cam_xpos[cam], data.cam_xmat[cam])
        return RgbdFrame(float(data.time), rgb, depth, self.intrinsics, p_wc, R_wc)

    def close(self) -> None:
        """Release the GL context."""
        self._renderer.close()

    def __enter__(self) -> EyeInHandRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
