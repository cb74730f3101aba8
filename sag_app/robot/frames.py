"""Frames and rotations shared by every layer: yaw, the Horizontal Frame, elementary rotations.

The Horizontal Frame H (paper Sec. II-D): origin at the base, xy plane horizontal, x along the
base x projected on the horizontal plane. Angles are in [rad], positions in [m].
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def quat_of_yaw(yaw: float) -> list[float]:
    """The unit quaternion ``[w, x, y, z]`` of a turn by ``yaw`` [rad] about z (MuJoCo's order)."""
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def rot_z(yaw: float) -> FloatArray:
    """Rotation (3, 3) about +z by ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(pitch: float) -> FloatArray:
    """Rotation (3, 3) about +y by ``pitch`` [rad] (positive: nose down)."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_zy(yaw: float, pitch: float, out: FloatArray | None = None) -> FloatArray:
    """``rot_z(yaw) @ rot_y(pitch)`` (3, 3) in closed form (into ``out`` when given)."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    flat = (cy * cp, -sy, cy * sp, sy * cp, cy, sy * sp, -sp, 0.0, cp)
    if out is None:
        return np.array(flat).reshape(3, 3)
    out.reshape(9)[:] = flat
    return out


def yaw_of(rot: FloatArray) -> float:
    """Heading of the body x axis projected on the ground plane [rad]."""
    return math.atan2(rot[1, 0], rot[0, 0])


_Angle = TypeVar("_Angle", float, FloatArray)


def wrap_angle(a: _Angle) -> _Angle:
    """Angle (or an array of angles) wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def wrap_quarter(angle: float) -> float:
    """``angle`` [rad] modulo a quarter turn, in ``[-pi/4, pi/4)`` (a box's faces repeat every
    quarter turn)."""
    return (angle + 0.25 * math.pi) % (0.5 * math.pi) - 0.25 * math.pi


def yaw_of_quat_xyzw(q: FloatArray) -> float:
    """Yaw of a unit quaternion (x, y, z, w) [rad]."""
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def rot_of_quat_xyzw(q: FloatArray) -> FloatArray:
    """Rotation matrix (3, 3) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(c) for c in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def world_to_h(p_w: FloatArray, p_base: FloatArray, yaw: float) -> FloatArray:
    """A world point in the Horizontal Frame of a base at ``p_base`` with heading ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = p_w - p_base
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])


def camera_yaw(R_w_mjcam: FloatArray) -> float:
    """Heading in the world of the optical axis of a MuJoCo camera frame (it looks along -z)
    [rad]: the "heading of the end-effector" that the walking base follows (Sec. III-B)."""
    return math.atan2(-R_w_mjcam[1, 2], -R_w_mjcam[0, 2])


def h_to_world(p_h: FloatArray, p_base: FloatArray, yaw: float) -> FloatArray:
    """A Horizontal-Frame point in the world."""
    c, s = math.cos(yaw), math.sin(yaw)
    return p_base + np.array([c * p_h[0] - s * p_h[1], s * p_h[0] + c * p_h[1], p_h[2]])
