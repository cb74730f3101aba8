"""The MuJoCo scene as rerun 3D entities: every geom once (static), body poses over time.

Entity layout (z up, metres)::

    world                        ViewCoordinates RIGHT_HAND_Z_UP
    world/bodies/<body>          Transform3D (static for bodies welded to the world)
    world/bodies/<body>/<geom>   Boxes3D | Capsules3D | Cylinders3D | Ellipsoids3D | Mesh3D

A geom's pose in its body is baked into the shape (centres and quaternions), so only the
bodies move. Body poses are buffered and sent as columns (:meth:`BodyPoses.flush`): one chunk
per body and flush instead of one message per body and tick.
"""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr
from numpy.typing import NDArray

from sag_app.sim.record_writer import Sink, sim_time_column

FloatArray = NDArray[np.float64]
GEOM = mujoco.mjtGeom
FLOOR_HALF_M = 10.0  # an infinite plane is drawn as this half-size slab [m]


def body_name(model: mujoco.MjModel, body: int) -> str:
    """The body's name, or ``body<id>`` for an unnamed one."""
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or f"body{body}"


def geom_name(model: mujoco.MjModel, geom: int) -> str:
    """The geom's name, or ``geom<id>`` for an unnamed one."""
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"geom{geom}"


def body_path(model: mujoco.MjModel, body: int) -> str:
    """Entity path of a body."""
    return f"world/bodies/{body_name(model, body)}"


def geom_rgba(model: mujoco.MjModel, geom: int) -> NDArray[np.uint8]:
    """The geom's colour (its material's when it has one), RGBA uint8 (4,)."""
    mat = int(model.geom_matid[geom])
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom]
    return np.asarray(np.clip(np.asarray(rgba) * 255.0, 0, 255), dtype=np.uint8)


def _xyzw(wxyz: FloatArray) -> rr.Quaternion:
    return rr.Quaternion(xyzw=[wxyz[1], wxyz[2], wxyz[3], wxyz[0]])


def _capsule(model: mujoco.MjModel, g: int, colour: NDArray[np.uint8]) -> rr.Capsules3D:
    radius, half = float(model.geom_size[g, 0]), float(model.geom_size[g, 1])
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[g])
    start = model.geom_pos[g] - rot.reshape(3, 3)[:, 2] * half  # rerun: from one end along +z
    return rr.Capsules3D(
        lengths=[2 * half],
        radii=[radius],
        translations=[start],
        quaternions=[_xyzw(model.geom_quat[g])],
        colors=[colour],
        fill_mode="solid",
    )


def _mesh(model: mujoco.MjModel, g: int, colour: NDArray[np.uint8]) -> rr.Mesh3D:
    mesh = int(model.geom_dataid[g])
    v0, nv = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    f0, nf = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[g])
    verts = model.mesh_vert[v0 : v0 + nv] @ rot.reshape(3, 3).T + model.geom_pos[g]
    return rr.Mesh3D(
        vertex_positions=verts, triangle_indices=model.mesh_face[f0 : f0 + nf], albedo_factor=colour
    )


def geom_archetype(model: mujoco.MjModel, g: int) -> object | None:
    """The rerun shape of one geom in its body frame, or None (invisible or unsupported)."""
    colour = geom_rgba(model, g)
    if colour[3] == 0:
        return None
    kind, size = int(model.geom_type[g]), model.geom_size[g]
    pose = {
        "centers": [model.geom_pos[g]],
        "quaternions": [_xyzw(model.geom_quat[g])],
        "colors": [colour],
        "fill_mode": "solid",
    }
    if kind == GEOM.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], **pose)
    if kind == GEOM.mjGEOM_PLANE:
        half = [size[0] or FLOOR_HALF_M, size[1] or FLOOR_HALF_M, 0.001]
        return rr.Boxes3D(half_sizes=[half], **pose)
    if kind == GEOM.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], **pose)
    if kind == GEOM.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], **pose)
    if kind == GEOM.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], **pose)
    if kind == GEOM.mjGEOM_CAPSULE:
        return _capsule(model, g, colour)
    if kind == GEOM.mjGEOM_MESH:
        return _mesh(model, g, colour)
    return None


def moving_bodies(model: mujoco.MjModel) -> list[int]:
    """Bodies with geoms whose pose can change (a joint above them, or mocap)."""
    has_geom = set(int(b) for b in model.geom_bodyid)
    moving = []
    for b in range(1, model.nbody):
        if b in has_geom and (model.body_weldid[b] != 0 or model.body_mocapid[b] >= 0):
            moving.append(b)
    return moving


def log_static_scene(rec: rr.RecordingStream, model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """Log z-up, every visible geom (static) and the poses of world-welded bodies.

    Returns:
        The number of geoms logged.
    """
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    moving = set(moving_bodies(model))
    for b in set(int(x) for x in model.geom_bodyid):
        if b != 0 and b not in moving:
            rec.log(body_path(model, b), _transform(data.xpos[b], data.xquat[b]), static=True)
    n = 0
    for g in range(model.ngeom):
        shape = geom_archetype(model, g)
        if shape is not None:
            path = f"{body_path(model, int(model.geom_bodyid[g]))}/{geom_name(model, g)}"
            rec.log(path, shape, static=True)  # type: ignore[arg-type]
            n += 1
    return n


def _transform(pos: FloatArray, quat_wxyz: FloatArray) -> rr.Transform3D:
    return rr.Transform3D(translation=pos, quaternion=_xyzw(quat_wxyz))


class BodyPoses(Sink):
    """World poses of the moving bodies, buffered and sent as columns on :meth:`flush`.

    The sim thread reads ``xpos``/``xquat`` of :func:`moving_bodies`; :meth:`add` and
    :meth:`flush` run where the recording is written.

    Args:
        paths: the moving bodies' entity paths, in :func:`moving_bodies` order.
        flush_every: samples per flush (one chunk per body).
    """

    def __init__(self, paths: list[str], flush_every: int = 100) -> None:
        self.paths = paths
        self.flush_every = flush_every
        self._t: list[float] = []
        self._pos: list[FloatArray] = []
        self._quat: list[FloatArray] = []

    @classmethod
    def of(cls, model: mujoco.MjModel, flush_every: int = 100) -> BodyPoses:
        """The poses of ``model``'s moving bodies."""
        return cls([body_path(model, b) for b in moving_bodies(model)], flush_every)

    def add(self, t: float, pos_w: FloatArray, quat_wxyz: FloatArray) -> None:
        """Buffer the poses (n, 3) [m] and quaternions (n, 4) w first at sim time ``t`` [s]."""
        self._t.append(t)
        self._pos.append(pos_w.astype(np.float32))
        self._quat.append(quat_wxyz[:, [1, 2, 3, 0]].astype(np.float32))
        if len(self._t) >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Send the buffered poses, one column chunk per body."""
        if not self._t:
            return
        times = sim_time_column(self._t)
        pos, quat = np.stack(self._pos), np.stack(self._quat)
        for k, path in enumerate(self.paths):
            cols = rr.Transform3D.columns(translation=pos[:, k], quaternion=quat[:, k])
            self.rec.send_columns(path, indexes=[times], columns=cols)
        self._t, self._pos, self._quat = [], [], []


def contact_force_w(model: mujoco.MjModel, data: mujoco.MjData, i: int) -> FloatArray:
    """Force of contact ``i`` on its second geom, in the world frame [N] (3,) (read only)."""
    wrench = np.zeros(6)
    mujoco.mj_contactForce(model, data, i, wrench)
    frame = data.contact.frame[i].reshape(3, 3)  # rows: normal, tangent 1, tangent 2
    return np.asarray(frame.T @ wrench[:3], dtype=float)
