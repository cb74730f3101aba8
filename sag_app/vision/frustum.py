"""View-frustum culling of an ``MjvScene``: geoms the camera cannot see are not drawn.

``mjr_render`` sends every geom of the scene through the GL pipeline; on software GL (Mesa
llvmpipe) the vertex work of the ~35 robot geoms behind or beside the eye-in-hand camera costs
about half a millisecond a frame. A geom whose bounding sphere lies wholly outside the view
frustum produces no fragment, and with shadows and reflections off it affects no other pixel:
hiding it leaves the image (colour and depth) bit-identical.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["FrustumCuller"]

_NONE = int(mujoco.mjtGeom.mjGEOM_NONE)  # drawn as nothing by mjr_render
_GEOM, _SITE = int(mujoco.mjtObj.mjOBJ_GEOM), int(mujoco.mjtObj.mjOBJ_SITE)
_MARGIN_M = 0.01  # spheres grown by this much: culling stays conservative


def _frustum_planes(cam: mujoco.MjvGLCamera, aspect: float) -> NDArray[np.float64]:
    """(6, 4) planes ``n·p_c > d`` outside (unit ``n``), in camera coordinates (x right, y up,
    z forward), from the GL camera's frustum [m] (width 0: ``aspect`` times the top)."""
    near, far = cam.frustum_near, cam.frustum_far
    half_w = cam.frustum_width / 2 if cam.frustum_width > 0 else aspect * cam.frustum_top
    left, right = cam.frustum_center - half_w, cam.frustum_center + half_w
    sides = ((near, 0.0, -right), (-near, 0.0, left), (0.0, near, -cam.frustum_top),
             (0.0, -near, cam.frustum_bottom))  # fmt: skip
    rows = [(*(np.array(n) / math.hypot(*n)), 0.0) for n in sides]
    rows += [(0.0, 0.0, -1.0, -near), (0.0, 0.0, 1.0, far)]
    return np.array(rows)


class FrustumCuller:
    """Hides the model geoms and sites of a scene that lie outside its camera's view frustum.

    Bounding spheres: ``geom_rbound`` for geoms (planes are never hidden), the sum of the three
    sizes for sites (at least their drawn extent whatever the type), grown by 1 cm. Their
    centres are ``geom_xpos`` / ``site_xpos``, what ``mjv_updateScene`` draws them at. Other
    scene geoms (decorations) are never hidden. The scene's order of objects is read each frame
    (two attributes a geom); the index arrays are rebuilt when it changes.

    Args:
        model: the model the scenes are built from.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        planes = model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
        self._geom_r = np.where(planes, np.inf, model.geom_rbound) + _MARGIN_M
        self._site_r = model.site_size.sum(axis=1) + _MARGIN_M
        self._layout: list[tuple[int, int]] = []
        self._geom_k = self._site_k = np.zeros(0, np.intp)  # scene indices
        self._geom_id = self._site_id = np.zeros(0, np.intp)  # object ids

    def cull(self, scene: mujoco.MjvScene, data: mujoco.MjData, aspect: float) -> int:
        """Mark the geoms of ``scene`` outside the frustum as not drawn; returns how many.

        Call between ``mjv_updateScene`` and ``mjr_render`` (the next update rebuilds the
        geoms). The frustum is the scene's mono view (its two GL cameras averaged, as
        ``mjr_render`` does without stereo); orthographic views are left alone.

        Args:
            scene: the scene, just updated from ``data``.
            data: the data it was updated from (object positions).
            aspect: viewport width / height.
        """
        cam = scene.camera[0]
        if cam.orthographic or scene.ngeom == 0:
            return 0
        geoms = scene.geoms
        layout = [(g.objtype, g.objid) for g in (geoms[k] for k in range(scene.ngeom))]
        if layout != self._layout:
            self._index(layout)
        pos = np.concatenate((data.geom_xpos[self._geom_id], data.site_xpos[self._site_id]))
        radius = np.concatenate((self._geom_r[self._geom_id], self._site_r[self._site_id]))
        fwd, up = np.asarray(cam.forward, np.float64), np.asarray(cam.up, np.float64)
        R_cw = np.array([np.cross(fwd, up), up, fwd])
        # a mono render views from the average of the scene's two (stereo) cameras, which sit
        # ±ipd/2 to the sides (mjv_averageCamera): camera[0]'s own position is off by 3.4 cm
        eye = (np.asarray(cam.pos, np.float64) + np.asarray(scene.camera[1].pos, np.float64)) / 2
        p_c = (pos - eye) @ R_cw.T
        planes = _frustum_planes(cam, aspect)
        beyond = p_c @ planes[:, :3].T - planes[:, 3]  # (n, 6) signed distances outside
        hidden = np.concatenate((self._geom_k, self._site_k))[(beyond > radius[:, None]).any(1)]
        for k in hidden.tolist():
            geoms[k].type = _NONE
        return len(hidden)

    def _index(self, layout: list[tuple[int, int]]) -> None:
        """Which scene geoms are model geoms and sites, and their ids."""
        self._layout = layout
        kinds = np.array([t for t, _ in layout])
        ids = np.array([i for _, i in layout])
        self._geom_k, self._site_k = np.flatnonzero(kinds == _GEOM), np.flatnonzero(kinds == _SITE)
        self._geom_id, self._site_id = ids[self._geom_k], ids[self._site_k]
