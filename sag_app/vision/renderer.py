"""Off-screen RGB-D rendering of the eye-in-hand camera with ``mujoco.Renderer``.

Headless GL: MuJoCo chooses its OpenGL backend once, when ``mujoco`` is first imported, from the
``MUJOCO_GL`` environment variable. This module sets ``MUJOCO_GL=egl`` if it is unset *before*
importing ``mujoco``; that only takes effect if nothing imported ``mujoco`` earlier. Entry points
that import the simulator first (the CLI, tests) should therefore set ``MUJOCO_GL`` themselves,
or import this module first. An explicit value (``osmesa``, ``glfw``) is always respected.
"""

from __future__ import annotations

import copy
import functools
import logging
import math
import os
from types import ModuleType

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from sag_app.errors import ConfigError, SagError  # noqa: E402
from sag_app.vision.camera_model import (  # noqa: E402
    Intrinsics,
    RgbdFrame,
    camera_id,
    optical_pose_from_mujoco,
)
from sag_app.vision.frustum import FrustumCuller  # noqa: E402


@functools.cache
def _gl() -> ModuleType:
    """PyOpenGL's GL module (a dependency of ``mujoco``), imported at first use: by then
    ``mujoco`` has chosen the GL platform PyOpenGL must use (``PYOPENGL_PLATFORM``)."""
    # its import logs at INFO that the optional OpenGL_accelerate is missing: not news to a user
    logging.getLogger("OpenGL.acceleratesupport").setLevel(logging.WARNING)
    from OpenGL import GL

    return GL


#: grid spacing [m] of the finite planes drawn for infinite ones (:func:`finite_planes`)
PLANE_GRID_M = 2.0
_MAX_PLANE_GRID = 200  # MuJoCo's mjMAXPLANEGRID: an infinite plane is 200 x 200 quads


def finite_planes(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` for rendering, whose infinite planes are finite planes of the same
    drawn extent with a coarse grid.

    MuJoCo draws an infinite plane as a square of half-side ``(2.1 zfar + 2 s) / 2`` (``s`` =
    2 / texrepeat, or ``2.1 zfar / 198`` untextured) cut into 200 x 200 quads: 40 000 quads
    through software GL's vertex stage for a floor of ~100 x 100 m, most of them far away and
    a few pixels wide. The finite plane here spans that square (rounded up to whole texture
    periods, so the checker keeps its phase) with quads ``2 * PLANE_GRID_M`` wide. Only the
    renderer's copy changes: collisions with a plane are infinite whatever its size.
    Per-vertex lighting on the coarser grid moves floor pixels by at most one level, and the
    floor's far edge (beyond the camera's far plane) by a few pixels; see ``docs/control.md``.
    """
    planes = np.flatnonzero(
        (model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE) & (model.geom_size[:, :2] <= 0).any(1)
    )
    if planes.size == 0:
        return model
    out = copy.copy(model)
    zfar = model.vis.map.zfar * model.stat.extent
    for g in planes.tolist():
        mat = int(model.geom_matid[g])
        size = out.geom_size[g]
        for k in range(2):
            if size[k] > 0:
                continue
            repeat = float(model.mat_texrepeat[mat, k]) if mat >= 0 else 0.0
            step = 2.0 / repeat if repeat > 0 else 2.1 * zfar / (_MAX_PLANE_GRID - 2)
            half = (2.1 * zfar + 2.0 * step) / 2.0
            period = 1.0 / repeat if repeat > 0 else 1.0
            size[k] = math.ceil(half / period) * period
        size[2] = PLANE_GRID_M
    return out


def plain_planes(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` for rendering, whose textured planes (the floor) are drawn in one
    colour: their material's colour times its texture's mean.

    On software GL a textured pixel costs several texel fetches and a mipmap level: the floor's
    checker, which fills most of a view that looks down, is about half of a whole frame's
    raster time (2 of 3.4 ms for 640 x 480 on this machine). Only the floor's pixel values
    change; its depth, and every other geom, are drawn as before.
    """
    planes = np.flatnonzero(model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE).tolist()
    textured = [g for g in planes if _texture_of(model, int(model.geom_matid[g])) >= 0]
    if not textured:
        return model
    out = copy.copy(model)
    for g in textured:
        mat = int(model.geom_matid[g])
        out.geom_rgba[g] = model.mat_rgba[mat]
        out.geom_rgba[g, :3] *= _texture_mean(model, _texture_of(model, mat))
        out.geom_matid[g] = -1
    return out


def _texture_of(model: mujoco.MjModel, mat: int) -> int:
    """The 2-D texture of material ``mat`` (its RGB role), or -1."""
    if mat < 0:
        return -1
    tex = int(model.mat_texid[mat, mujoco.mjtTextureRole.mjTEXROLE_RGB])
    return tex if tex >= 0 and model.tex_type[tex] == mujoco.mjtTexture.mjTEXTURE_2D else -1


def _texture_mean(model: mujoco.MjModel, tex: int) -> NDArray[np.float64]:
    """The mean RGB of texture ``tex`` in [0, 1]."""
    n = int(model.tex_width[tex] * model.tex_height[tex])
    channels = int(model.tex_nchannel[tex])
    adr = int(model.tex_adr[tex])
    texels = model.tex_data[adr : adr + n * channels].reshape(n, channels)[:, :3]
    return texels.mean(axis=0) / 255.0


class EyeInHandRenderer:
    """Renders RGB and metric depth of one MuJoCo camera in a single GL pass.

    Built on MuJoCo's low-level API rather than ``mujoco.Renderer``, which renders the scene
    twice for colour and depth: here one ``mjr_render`` is read back as colour and depth
    together. Shadows, reflections and the skybox are off, and multisampling is off by default
    (the off-screen buffer is created with ``multisamples`` samples): on the software GL of a
    headless machine (Mesa llvmpipe) each of these costs milliseconds per frame. Geoms outside
    the view frustum are not drawn (:class:`~sag_app.vision.frustum.FrustumCuller`, the same
    image). ``textured_planes=False`` draws textured planes in their mean colour
    (:func:`plain_planes`).

    ``render(data, region)`` renders only a rectangle of the image, for a detector that reads
    nothing else: a stencil mask limits the GL pass to it and only it is read back, so its
    pixels are bit-identical to the whole frame's (the same projection, the same fragments)
    for a fraction of the fill and read-back cost.

    Depth is the z-distance along the optical axis in metres, recovered from MuJoCo's
    reversed-Z depth buffer with the near/far planes ``vis.map.znear/zfar * stat.extent``
    (the same conversion as ``mujoco.Renderer``); pixels seeing nothing hold the far distance.

    Args:
        model: the MuJoCo model; its ``<visual><global offwidth offheight>`` must be at least
            the requested size.
        camera_name: name of the camera (``sag_app.robot.names.CAMERA`` for the robot).
        width: image width [px].
        height: image height [px].
        multisamples: anti-aliasing samples of the off-screen buffer (0 = none, MuJoCo's
            default is 4). The model's ``vis.quality.offsamples`` is restored afterwards.
        textured_planes: draw the planes' textures (False: their mean colour).

    Raises:
        ModelError: unknown camera.
        ConfigError: the image is larger than the model's off-screen buffer.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera_name: str,
        width: int,
        height: int,
        multisamples: int = 0,
        textured_planes: bool = True,
    ) -> None:
        off_w, off_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
        if width > off_w or height > off_h:
            raise ConfigError(
                f"render size {width}x{height} exceeds the model's off-screen buffer "
                f"{off_w}x{off_h}; raise <visual><global offwidth/offheight> in the MJCF"
            )
        model = finite_planes(model)
        if not textured_planes:
            model = plain_planes(model)
        self._model = model
        self._cam_id = camera_id(model, camera_name)
        extent = model.stat.extent
        near = np.float32(model.vis.map.znear * extent)
        far = np.float32(model.vis.map.zfar * extent)
        # glFrustum's coefficients in float32 (as GL computes them), mapped to reversed Z
        c = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)
        d = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))
        self._depth_c, self._depth_d = np.float64(c), np.float64(d)
        self.intrinsics = Intrinsics.from_mujoco(model, camera_name, width, height)
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._aspect = width / height
        self._culler = FrustumCuller(model)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = self._cam_id
        self._option = mujoco.MjvOption()
        self._scene = mujoco.MjvScene(model, maxgeom=max(1000, 2 * model.ngeom))
        for flag in (
            mujoco.mjtRndFlag.mjRND_SHADOW,
            mujoco.mjtRndFlag.mjRND_REFLECTION,
            mujoco.mjtRndFlag.mjRND_SKYBOX,
        ):
            self._scene.flags[flag] = False
        self._gl = mujoco.GLContext(off_w, off_h)
        self._gl.make_current()
        self._context = self._make_context(model, multisamples)
        self._rgb_raw = np.empty((height, width, 3), np.uint8)
        self._depth_raw = np.empty((height, width), np.float32)
        self._depth_64 = np.empty((height, width), np.float64)

    @staticmethod
    def _make_context(model: mujoco.MjModel, multisamples: int) -> mujoco.MjrContext:
        """Off-screen MjrContext with ``multisamples`` samples, reversed-Z depth read-back."""
        saved = int(model.vis.quality.offsamples)
        model.vis.quality.offsamples = multisamples
        try:
            context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        finally:
            model.vis.quality.offsamples = saved
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
        context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        return context

    def render(
        self, data: mujoco.MjData, region: tuple[int, int, int, int] | None = None
    ) -> RgbdFrame:
        """Render the current state of ``data`` (kinematics must be up to date).

        The camera pose is read from ``data.cam_xpos`` / ``data.cam_xmat``, the same quantities
        the scene is built from, so image and pose are consistent.

        Args:
            data: the state to render.
            region: ``(u_min, v_min, u_max, v_max)``, inclusive pixel bounds with row 0 at the
                top: render only these pixels (the frame's ``region``; elsewhere rgb and depth
                are 0). None: the whole image.

        Returns:
            A fresh :class:`RgbdFrame` (its arrays are read-only and not reused).

        Raises:
            ConfigError: a region outside the image or empty.
        """
        self._update_scene(data, "render")
        if region is None:
            mujoco.mjr_render(self._rect, self._scene, self._context)
            mujoco.mjr_readPixels(self._rgb_raw, self._depth_raw, self._rect, self._context)
            rgb = np.ascontiguousarray(self._rgb_raw[::-1])  # GL rows start at the bottom
            depth = self._metric_depth(self._depth_raw, self._depth_64)
        else:
            rgb, depth = self._render_region(region)
        rgb.flags.writeable = False
        depth.flags.writeable = False
        cam = self._cam_id
        p_wc, R_wc = optical_pose_from_mujoco(data.cam_xpos[cam], data.cam_xmat[cam])
        return RgbdFrame(float(data.time), rgb, depth, self.intrinsics, p_wc, R_wc, region)

    def _update_scene(self, data: mujoco.MjData, caller: str) -> None:
        """Make the GL context current and build the camera's culled scene from ``data``."""
        if self._gl is None:
            raise SagError(f"EyeInHandRenderer.{caller}() after close()")
        self._gl.make_current()
        mujoco.mjv_updateScene(self._model, data, self._option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)  # fmt: skip
        self._culler.cull(self._scene, data, self._aspect)

    def render_coarse(self, data: mujoco.MjData, factor: int) -> NDArray[np.uint8]:
        """The whole view's colour at ``1 / factor`` of the resolution (no depth), row 0 at the
        top: ``(H // factor, W // factor, 3)``, a fresh array.

        The same camera, scene and culling as :meth:`render`, drawn into a smaller viewport:
        its pixel ``(i, j)`` samples the view where the whole frame's pixels ``factor i ..
        factor i + factor - 1`` (and rows alike) meet. For a probe of what the whole frame may
        hold; with ``factor`` 2 every 3 x 3 block of the whole frame's pixels holds a sample.
        """
        if factor < 1:
            raise ConfigError(f"coarse render factor must be >= 1, got {factor}")
        w, h = self.intrinsics.width // factor, self.intrinsics.height // factor
        self._update_scene(data, "render_coarse")
        rect = mujoco.MjrRect(0, 0, w, h)
        mujoco.mjr_render(rect, self._scene, self._context)
        rgb = np.empty((h, w, 3), np.uint8)
        mujoco.mjr_readPixels(rgb, None, rect, self._context)
        return np.ascontiguousarray(rgb[::-1])

    def _render_region(
        self, region: tuple[int, int, int, int]
    ) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """``mjr_render`` through a stencil that passes only ``region``, read back there.

        ``mjr_render`` clears and draws the whole viewport (it switches the scissor test off
        after its clear) but leaves the stencil buffer and test alone when reflections are off:
        a stencil of 1 inside the region, tested for equality, discards every other fragment
        before it is shaded. Pixels inside are computed exactly as in a whole render.
        """
        width, height = self.intrinsics.width, self.intrinsics.height
        u0, v0, u1, v1 = region
        if not (0 <= u0 <= u1 < width and 0 <= v0 <= v1 < height):
            raise ConfigError(f"render region {region} is not inside the {width}x{height} image")
        w, h, y = u1 - u0 + 1, v1 - v0 + 1, height - 1 - v1  # y: GL row of the region's bottom
        gl = _gl()
        gl.glEnable(gl.GL_SCISSOR_TEST)
        gl.glScissor(0, 0, width, height)
        gl.glClearStencil(0)
        gl.glClear(gl.GL_STENCIL_BUFFER_BIT)
        gl.glScissor(u0, y, w, h)
        gl.glClearStencil(1)
        gl.glClear(gl.GL_STENCIL_BUFFER_BIT)
        gl.glDisable(gl.GL_SCISSOR_TEST)
        gl.glEnable(gl.GL_STENCIL_TEST)
        gl.glStencilFunc(gl.GL_EQUAL, 1, 0xFF)
        gl.glStencilOp(gl.GL_KEEP, gl.GL_KEEP, gl.GL_KEEP)
        try:
            mujoco.mjr_render(self._rect, self._scene, self._context)
        finally:
            gl.glDisable(gl.GL_STENCIL_TEST)
            gl.glClearStencil(0)
        rgb_part = np.empty((h, w, 3), np.uint8)
        depth_part = np.empty((h, w), np.float32)
        mujoco.mjr_readPixels(rgb_part, depth_part, mujoco.MjrRect(u0, y, w, h), self._context)
        rgb = np.zeros((height, width, 3), np.uint8)
        depth = np.zeros((height, width), np.float32)
        rgb[v0 : v1 + 1, u0 : u1 + 1] = rgb_part[::-1]
        depth[v0 : v1 + 1, u0 : u1 + 1] = self._metric_depth(depth_part, np.empty((h, w)))
        return rgb, depth

    def _metric_depth(
        self, raw: NDArray[np.float32], work: NDArray[np.float64]
    ) -> NDArray[np.float32]:
        """Reversed-Z window depth in [0, 1] → z-distance [m], flipped to row 0 at the top."""
        np.add(raw, self._depth_c, out=work)
        np.divide(self._depth_d, work, out=work)
        return work[::-1].astype(np.float32)

    def close(self) -> None:
        """Release the GL resources (idempotent)."""
        if self._gl is not None:
            self._context.free()
            self._gl.free()
            self._gl = None

    def __enter__(self) -> EyeInHandRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
