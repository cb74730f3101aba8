"""Pinhole model of the eye-in-hand camera: intrinsics, frames and the RGB-D frame snapshot.

Conventions (used by every vision module):

* **Pixel coordinates** ``(u, v)``: ``u`` = column, ``v`` = row, row 0 at the top of the image,
  the centre of pixel ``[row, col]`` at ``(u, v) = (col, row)`` (the OpenCV convention). An ideal
  camera therefore has its principal point at ``((W - 1) / 2, (H - 1) / 2)``.
* **Optical frame** (ROS/ViSP/OpenCV): z forward along the optical axis, x right, y down.
  Normalised image coordinates ``x = X / Z``, ``y = Y / Z`` of a point ``(X, Y, Z)`` in it.
* **MuJoCo camera frame**: looks along its local -z, +y up, +x right. The two frames share the
  origin; ``R_MJCAM_OPT = diag(1, -1, -1)`` maps optical-frame coordinates into MuJoCo-camera
  coordinates (and, being symmetric and involutive, back).
* **Depth** is the z-distance along the optical axis in metres (what a RealSense and MuJoCo's
  linearised depth buffer report), not the Euclidean length of the ray.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np
from numpy.typing import NDArray

from sag_app.errors import ConfigError, ModelError

if TYPE_CHECKING:
    import mujoco

FloatArray = NDArray[np.float64]

#: rotation from the optical frame to MuJoCo's camera frame (and back): diag(1, -1, -1)
R_MJCAM_OPT: Final[FloatArray] = np.diag([1.0, -1.0, -1.0])
R_MJCAM_OPT.flags.writeable = False


@dataclass(frozen=True, slots=True)
class Intrinsics:
    """Ideal pinhole intrinsics (no distortion), in pixels.

    Attributes:
        fx: focal length along u [px].
        fy: focal length along v [px].
        cx: principal point, column [px].
        cy: principal point, row [px].
        width: image width W [px].
        height: image height H [px].
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ConfigError(f"image size must be positive, got {self.width}x{self.height}")
        if not (self.fx > 0.0 and self.fy > 0.0):
            raise ConfigError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")

    @classmethod
    def from_fovy(cls, fovy_deg: float, width: int, height: int) -> Intrinsics:
        """Intrinsics of a MuJoCo-style camera: vertical field of view, square pixels.

        ``fy = (H / 2) / tan(fovy / 2)``, ``fx = fy``, principal point at the image centre.

        Args:
            fovy_deg: vertical field of view [deg], in (0, 180).
            width: image width [px].
            height: image height [px].
        """
        if not 0.0 < fovy_deg < 180.0:
            raise ConfigError(f"fovy must be in (0, 180) deg, got {fovy_deg}")
        f = 0.5 * height / math.tan(0.5 * math.radians(fovy_deg))
        return cls(f, f, 0.5 * (width - 1), 0.5 * (height - 1), width, height)

    @classmethod
    def from_mujoco(
        cls, model: mujoco.MjModel, camera_name: str, width: int, height: int
    ) -> Intrinsics:
        """Intrinsics of the named MuJoCo camera rendered at ``width`` x ``height``.

        Raises:
            ModelError: the camera does not exist (the message lists the cameras), or it is
                specified by a sensor size / focal length, which this model does not support.
        """
        cam_id = camera_id(model, camera_name)
        if np.any(model.cam_sensorsize[cam_id] > 0.0):
            raise ModelError(
                f"camera {camera_name!r} uses sensorsize/focal; only fovy cameras are supported"
            )
        return cls.from_fovy(float(model.cam_fovy[cam_id]), width, height)

    def pixel_to_normalised(self, u: float, v: float) -> tuple[float, float]:
        """Pixel ``(u, v)`` [px] → normalised image coordinates ``(x, y)`` [-]."""
        return (u - self.cx) / self.fx, (v - self.cy) / self.fy

    def normalised_to_pixel(self, x: float, y: float) -> tuple[float, float]:
        """Normalised image coordinates ``(x, y)`` [-] → pixel ``(u, v)`` [px]."""
        return self.cx + self.fx * x, self.cy + self.fy * y

    def back_project(self, u: float, v: float, depth: float) -> FloatArray:
        """Pixel and z-depth → 3D point in the optical frame [m], (3,)."""
        x, y = self.pixel_to_normalised(u, v)
        return np.array([x * depth, y * depth, depth])

    def project(self, p_c: FloatArray) -> tuple[float, float]:
        """3D point in the optical frame [m] (3,), Z > 0 → pixel ``(u, v)`` [px]."""
        return self.normalised_to_pixel(p_c[0] / p_c[2], p_c[1] / p_c[2])


def camera_id(model: mujoco.MjModel, camera_name: str) -> int:
    """Id of a named MuJoCo camera; :class:`ModelError` listing the valid names if missing."""
    import mujoco

    cam_id = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera_name))
    if cam_id < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
        raise ModelError(f"no camera named {camera_name!r} in the model; cameras: {names}")
    return cam_id


def optical_pose_from_mujoco(
    cam_xpos: FloatArray, cam_xmat: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """World pose of the optical frame from MuJoCo's camera pose.

    Args:
        cam_xpos: camera position in the world [m], (3,) (``data.cam_xpos[id]``).
        cam_xmat: camera orientation, (9,) row-major or (3, 3) (``data.cam_xmat[id]``); its
            columns are the MuJoCo camera axes in world coordinates.

    Returns:
        ``(p_wc, R_wc)``: optical-frame origin [m] (3,) and orientation (3, 3), fresh arrays.
    """
    R_w_mjcam = np.asarray(cam_xmat, dtype=np.float64).reshape(3, 3)
    return np.array(cam_xpos, dtype=np.float64), R_w_mjcam @ R_MJCAM_OPT


@dataclass(frozen=True, slots=True, eq=False)
class RgbdFrame:
    """One rendered eye-in-hand RGB-D frame and the camera pose it was taken from.

    Attributes:
        t: simulation time of the render [s].
        rgb: colour image (H, W, 3) uint8, RGB order, row 0 at the top.
        depth: z-depth along the optical axis (H, W) float32 [m]; pixels with no geometry hold
            the far clipping distance (pixels outside a ``region`` hold 0).
        intrinsics: pinhole intrinsics of the image.
        p_wc: optical-frame origin in the world at render time [m], (3,).
        R_wc: optical-frame orientation in the world at render time (3, 3) (columns = optical
            axes in world coordinates).
        region: None for a whole frame; else the only pixels rendered, ``(u_min, v_min,
            u_max, v_max)`` inclusive (elsewhere rgb and depth are 0). The vision worker
            renders just a detection's region of interest when that is all it reads.
    """

    t: float
    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    intrinsics: Intrinsics
    p_wc: FloatArray
    R_wc: FloatArray
    region: tuple[int, int, int, int] | None = None

    def __post_init__(self) -> None:
        shape = (self.intrinsics.height, self.intrinsics.width)
        if self.rgb.shape != (*shape, 3) or self.depth.shape != shape:
            raise ConfigError(
                f"frame arrays rgb {self.rgb.shape} / depth {self.depth.shape} do not match "
                f"the intrinsics {shape}"
            )
