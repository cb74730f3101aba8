"""Geometry of the mission (paper Sec. III) in the Horizontal Frame H of the base.

H: origin at the base, xy plane horizontal, x along the base x projected on the horizontal plane.
Angles on the wrist's search circle are measured in H about +z from +x (left positive); the
circle is centred on the arm's vertical axis through the shoulder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sag_app.control.trunk import wrap_angle as wrap_angle  # one definition, re-exported

FloatArray = NDArray[np.float64]


def yaw_of_quat_xyzw(q: FloatArray) -> float:
    """Yaw of a unit quaternion (x, y, z, w) [rad]."""
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def world_to_h(p_w: FloatArray, p_base: FloatArray, yaw: float) -> FloatArray:
    """A world point in the Horizontal Frame of a base at ``p_base`` with heading ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = p_w - p_base
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])


def camera_yaw(R_w_mjcam: FloatArray) -> float:
    """Heading in the world of the optical axis of a MuJoCo camera frame (it looks along -z)
    [rad]: the "heading of the end-effector" that the walking base follows (Sec. III-B)."""
    return math.atan2(-R_w_mjcam[1, 2], -R_w_mjcam[0, 2])


def shoulder_distance(p_obj_h: FloatArray, shoulder_h: FloatArray) -> float:
    """Horizontal distance shoulder → object, both in the Horizontal Frame [m]."""
    rel = p_obj_h - shoulder_h
    return float(np.hypot(rel[0], rel[1]))


SLOW_DOWN_M = 0.4  # walking towards the object slows down over this last distance [m]


def approach_speed(remaining_m: float, v_max: float) -> float:
    """Forward speed with ``remaining_m`` to go: ``v_max``, down to a quarter over the last
    :data:`SLOW_DOWN_M` [m/s]."""
    return v_max * float(np.clip(remaining_m / SLOW_DOWN_M, 0.25, 1.0))


def h_to_world(p_h: FloatArray, p_base: FloatArray, yaw: float) -> FloatArray:
    """A Horizontal-Frame point in the world."""
    c, s = math.cos(yaw), math.sin(yaw)
    return p_base + np.array([c * p_h[0] - s * p_h[1], s * p_h[0] + c * p_h[1], p_h[2]])


@dataclass(frozen=True)
class SearchCircle:
    """The wrist point's circular search path around the arm base (paper Fig. 2).

    Attributes:
        centre_h: centre of the circle in H (the arm's vertical axis at ``height``) [m] (3,).
        radius: circle radius, below the wrist's maximum distance from the arm base [m].
        limit: |angle| of the limit points A (left, +) and B (right, -) [rad]; the arc behind,
            beyond A and B, is forbidden (self-collision, occlusion by the trunk).
    """

    centre_h: FloatArray
    radius: float
    limit: float

    def point(self, angle: float) -> FloatArray:
        """Wrist point on the circle at ``angle`` (clamped to [B, A]) [m] (3,)."""
        a = self.clamp(angle)
        return self.centre_h + self.radius * np.array([math.cos(a), math.sin(a), 0.0])

    def clamp(self, angle: float) -> float:
        """An angle limited to the allowed arc [-limit, limit]."""
        return max(-self.limit, min(self.limit, wrap_angle(angle)))

    def angle_towards(self, p_h: FloatArray) -> float:
        """Where the wrist point goes to face an object at ``p_h`` (paper Sec. III-B).

        The paper intersects the circle with the segment base → object. Our base origin lies
        outside the wrist circle (the arm sits on the front of the trunk), so for objects to the
        side or behind that segment misses the circle; we use the segment from the circle's
        centre (the arm's axis) instead, which meets the circle exactly once, at the object's
        bearing seen from the arm. On the forbidden arc the result is clamped to A or B.
        """
        rel = np.asarray(p_h[:2], dtype=float) - self.centre_h[:2]
        if float(rel @ rel) < 1e-12:
            return 0.0
        return self.clamp(math.atan2(rel[1], rel[0]))


def pointing_target(
    p_wr_h: FloatArray, azimuth: float, depression: float, reach: float
) -> FloatArray:
    """End-effector target at distance ``reach`` from the wrist point, pointing along
    ``azimuth`` (about +z of H) and ``depression`` (below the horizontal) [m] (3,)."""
    cd = math.cos(depression)
    direction = np.array([cd * math.cos(azimuth), cd * math.sin(azimuth), -math.sin(depression)])
    return p_wr_h + reach * direction


def grasp_pitch(p_obj_shoulder: FloatArray, gain: float, limit: float) -> float:
    """Base pitch of eq. 14, θ = atan(z_so / x_so), scaled by ``gain`` and clamped.

    ``p_obj_shoulder`` is the object relative to the shoulder in the base frame. The sign is
    that of :class:`~sag_app.control.references.BaseReference` (positive nose down): an
    object below the shoulder gives a positive (lean down) pitch.
    """
    x_so, z_so = float(p_obj_shoulder[0]), float(p_obj_shoulder[2])
    theta = -math.atan2(z_so, max(x_so, 1e-6))
    return max(-limit, min(limit, gain * theta))
