"""A depth image thinned to a point cloud in the camera's optical frame.

Every ``stride``-th pixel of every ``stride``-th row whose depth is valid (beyond ``min_range``,
within ``max_range``; the renderer's far plane and the noise model's holes fall outside)
becomes a point ``(x d, y d, d)``, with ``(x, y)`` the pixel's normalised coordinates. The
normalised grid is computed once; a frame costs one mask and three products.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sag_app.vision.camera_model import Intrinsics

__all__ = ["DepthSampler"]


class DepthSampler:
    """Thin a depth image (H, W) to optical-frame points [m] (N, 3) float32.

    Args:
        intrinsics: the image's pinhole intrinsics.
        stride: keep every ``stride``-th pixel along both axes.
        min_range: the depths kept are above this [m] ...
        max_range: ... and below this [m].
    """

    def __init__(
        self, intrinsics: Intrinsics, stride: int, min_range: float, max_range: float
    ) -> None:
        if stride < 1:
            raise ValueError(f"stride must be >= 1, got {stride}")
        self.stride, self.min_range, self.max_range = stride, min_range, max_range
        u = np.arange(0, intrinsics.width, stride, dtype=np.float64)
        v = np.arange(0, intrinsics.height, stride, dtype=np.float64)
        uu, vv = np.meshgrid(u, v)
        self._x = ((uu - intrinsics.cx) / intrinsics.fx).astype(np.float32)
        self._y = ((vv - intrinsics.cy) / intrinsics.fy).astype(np.float32)

    def points(self, depth: NDArray[np.float32]) -> NDArray[np.float32]:
        """The valid sampled pixels as points in the optical frame [m] (N, 3)."""
        s = self.stride
        d = depth[::s, ::s]
        keep = (d > self.min_range) & (d < self.max_range)
        z = d[keep]
        out = np.empty((z.size, 3), dtype=np.float32)
        out[:, 0] = self._x[keep] * z
        out[:, 1] = self._y[keep] * z
        out[:, 2] = z
        return out
