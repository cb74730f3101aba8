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

from sag_app.robot.frames import h_to_world, wrap_angle

FloatArray = NDArray[np.float64]
CIRCLE_POINTS = 48  # points of the drawn search circle


def shoulder_distance(p_obj_h: FloatArray, shoulder_h: FloatArray) -> float:
    """Horizontal distance shoulder → object, both in the Horizontal Frame [m]."""
    rel = p_obj_h - shoulder_h
    return float(np.hypot(rel[0], rel[1]))


SLOW_DOWN_M = 0.4  # walking towards the object slows down over this last distance [m]


def approach_speed(remaining_m: float, v_max: float) -> float:
    """Forward speed with ``remaining_m`` to go: ``v_max``, down to a quarter over the last
    :data:`SLOW_DOWN_M` [m/s]."""
    return v_max * float(np.clip(remaining_m / SLOW_DOWN_M, 0.25, 1.0))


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

    def angle_towards(self, p_h: FloatArray, side: float = 0.0) -> float:
        """Where the wrist point goes to face an object at ``p_h`` (paper Sec. III-B).

        The paper intersects the circle with the segment base → object. Our base origin lies
        outside the wrist circle (the arm sits on the front of the trunk), so for objects to the
        side or behind that segment misses the circle; we use the segment from the circle's
        centre (the arm's axis) instead, which meets the circle exactly once, at the object's
        bearing seen from the arm. On the forbidden arc the result is clamped to A or B: to
        the limit on ``side`` (+1 A, -1 B) when one is given, else to the nearer one.
        """
        rel = np.asarray(p_h[:2], dtype=float) - self.centre_h[:2]
        if float(rel @ rel) < 1e-12:
            return 0.0
        angle = math.atan2(rel[1], rel[0])
        if side != 0.0 and abs(angle) > self.limit:
            return math.copysign(self.limit, side)
        return self.clamp(angle)

    def approach_point(self, p_h: FloatArray, offset: float = 0.0, side: float = 0.0) -> FloatArray:
        """The wrist point of the Approach for an object at ``p_h``: on the circle at the
        object's bearing (:meth:`angle_towards`, ``side`` as there), or ``offset`` [rad] to its
        right (negative: to its left).

        At the object's bearing the forearm points along the line of sight, so a camera looking
        level (an object at shoulder height) has J6 = 0, the wrist's singularity; an offset
        turns the forearm off that line and J6 away from 0 (``mission.circle_offset_deg``).
        Clamped to the allowed arc.
        """
        return self.point(self.angle_towards(p_h, side) - offset)


def pointing_target(
    p_wr_h: FloatArray, azimuth: float, depression: float, reach: float
) -> FloatArray:
    """End-effector target at distance ``reach`` from the wrist point, pointing along
    ``azimuth`` (about +z of H) and ``depression`` (below the horizontal) [m] (3,)."""
    cd = math.cos(depression)
    direction = np.array([cd * math.cos(azimuth), cd * math.sin(azimuth), -math.sin(depression)])
    return p_wr_h + reach * direction


def grasp_pitch(p_obj_shoulder: FloatArray, gain: float, limit: float) -> float:
    """Base pitch of eq. 14, θ = atan(z_so / x_so), scaled by ``gain`` and clamped to ``limit``.

    ``p_obj_shoulder`` is the object relative to the shoulder in the (level) base frame. The
    sign is that of :class:`~sag_app.control.references.BaseReference` (positive nose down): an
    object below the shoulder gives a positive (lean down) pitch. ``gain`` = 1 is the paper's law;
    ``limit`` [rad] is what the standing legs allow (``mission.pitch_limit``).
    """
    x_so, z_so = float(p_obj_shoulder[0]), float(p_obj_shoulder[2])
    theta = -math.atan2(z_so, max(x_so, 1e-6))
    return max(-limit, min(limit, gain * theta))


# --- the grasp's reach in a pitched base (paper Sec. III-C) -----------------------------------
#: The wrist point is clear of the trunk in front of this base-frame x [m] (collision box front
#: face 0.58 m, the mesh 0.655 m, plus the forearm's ~0.05 m radius) ...
TRUNK_CLEAR_X = 0.70
#: ... or above this base-frame z [m] (box top 0.21 m plus the arm's links).
TRUNK_CLEAR_Z = 0.30
#: Largest shoulder-WR distance planned [m]: the Shelbow's links give 0.734 m stretched, where
#: the arm is singular and the soft 50 N/m spring can no longer hold the point.
ARM_REACH_M = 0.68
#: The Shelbow's links stretched, shoulder to WR [m]: no wrist point farther than this is
#: reachable at all.
ARM_STRETCHED_M = 0.734
#: Smallest shoulder-WR distance planned [m]: the elbow limit (J4 ±2.57 rad) allows 0.232 m.
ARM_FOLD_M = 0.30
#: Steps of the grasp approach's dip below the horizontal when the object's height is not
#: reachable [rad] (:func:`grasp_dip`).
DIP_STEP = math.radians(5.0)


def rot_y_t(p: FloatArray, pitch: float) -> FloatArray:
    """A Horizontal-Frame vector in the base frame of a base pitched ``pitch`` (nose down +)."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([c * p[0] - s * p[2], p[1], s * p[0] + c * p[2]])


def rot_y_v(p: FloatArray, pitch: float) -> FloatArray:
    """A base-frame vector in the Horizontal Frame (the inverse of :func:`rot_y_t`)."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]])


def clear_of_trunk(p_h: FloatArray, pitch: float) -> bool:
    """Is a wrist point (in H) in front of or above the trunk of a base pitched ``pitch``?"""
    x_b, _, z_b = rot_y_t(p_h, pitch)
    return bool(x_b >= TRUNK_CLEAR_X or z_b >= TRUNK_CLEAR_Z)


def lift_clear(p_h: FloatArray, pitch: float) -> FloatArray:
    """The wrist point raised (in H) just enough to pass over the trunk, if it must be."""
    if clear_of_trunk(p_h, pitch):
        return np.asarray(p_h, dtype=float).copy()
    c, s = math.cos(pitch), math.sin(pitch)
    out = np.asarray(p_h, dtype=float).copy()
    out[2] = (TRUNK_CLEAR_Z - s * out[0]) / c  # base-frame z = TRUNK_CLEAR_Z
    return out


def approach_unit(
    shoulder_h: FloatArray, obj_h: FloatArray, dip: float, turn: float = 0.0
) -> FloatArray:
    """Unit approach direction (3,) in H: horizontally from the shoulder towards the object,
    turned ``turn`` [rad] about the vertical through the object (counter-clockwise seen from
    above), tilted ``dip`` below the horizontal [rad]."""
    rel = obj_h[:2] - shoulder_h[:2]
    u = rel / max(float(np.linalg.norm(rel)), 1e-6)
    if turn:
        c, s = math.cos(turn), math.sin(turn)
        u = np.array([c * u[0] - s * u[1], s * u[0] + c * u[1]])
    return np.array([math.cos(dip) * u[0], math.cos(dip) * u[1], -math.sin(dip)])


def grasp_dip(
    obj_h: FloatArray,
    shoulder_h: FloatArray,
    pitch: float,
    wr_to_ee: float,
    dip_min: float,
    dip_max: float,
    turn: float = 0.0,
) -> float:
    """The smallest dip [rad] in [dip_min, dip_max] (steps of :data:`DIP_STEP`) for which the
    grasp's wrist point ``obj_h - wr_to_ee u(dip, turn)`` (:func:`approach_unit`) is clear of
    the trunk and within the arm's reach from the shoulder; ``dip_max`` if none is.

    ``dip_min`` = 0 is the paper's grasp: the wrist point at the object's height. Where that
    point is inside the trunk or out of reach (a low seat with the base at its pitch limit),
    tilting the approach down is the nearest grasp that works.
    """
    n = max(0, int(math.floor((dip_max - dip_min) / DIP_STEP + 1e-9)))
    for k in range(n + 1):
        dip = dip_min + k * DIP_STEP
        wr = obj_h - wr_to_ee * approach_unit(shoulder_h, obj_h, dip, turn)
        reach = float(np.linalg.norm(wr - shoulder_h))
        if clear_of_trunk(wr, pitch) and ARM_FOLD_M <= reach <= ARM_REACH_M:
            return dip
    return dip_max


def grasp_distance(
    shoulder_b: FloatArray, z_obj: float, wr_to_ee: float, r_wr: float, gain: float, limit: float
) -> float:
    """Horizontal shoulder-object distance [m] (level base) to walk to before pitching.

    The base pitch of eq. 14 moves the shoulder forward and down (0.13 m and 0.12 m at 0.3 rad
    here); the distance is chosen so that, at the pitch eq. 14 then gives, the grasp's wrist
    point at the object's height ``z_obj`` (in H) lies ``r_wr`` from the shoulder, ``wr_to_ee``
    behind the object. A fixed point of ``d -> pitch(d) -> d``, a few iterations. Where
    ``r_wr`` does not reach down to the object's height, the wrist point goes under the
    shoulder (the reach's dip does the rest, :func:`grasp_dip`).
    """
    d = wr_to_ee + r_wr
    for _ in range(8):
        pitch = grasp_pitch(np.array([d, 0.0, z_obj - shoulder_b[2]]), gain, limit)
        sh = rot_y_v(shoulder_b, pitch)
        dz = z_obj - sh[2]
        horizontal = math.sqrt(max(r_wr * r_wr - dz * dz, 0.0))
        d = (sh[0] - shoulder_b[0]) + wr_to_ee + horizontal
    return d


def prepare_point(
    obj_h: FloatArray,
    shoulder_h: FloatArray,
    pitch: float,
    wr_to_ee: float,
    standoff: float,
    min_standoff: float,
) -> FloatArray:
    """Wrist point (3,) in H to watch the object from while preparing the grasp.

    On the horizontal line from the shoulder through the grasp point ``obj_h``, at its height
    (paper III-C), ``wr_to_ee`` plus a camera standoff behind it: the largest standoff in
    [``min_standoff``, ``standoff``] whose point is clear of the trunk and off the folded
    arm (:data:`ARM_FOLD_M` + 5 cm from the shoulder). Where none is (a low object, the base
    not yet pitched), the point at ``min_standoff`` lifted over the trunk: the camera looks
    down at the object from there, and the forearm, down from the elbow, keeps J6 bent.
    """
    u = approach_unit(shoulder_h, obj_h, 0.0)
    for k in range(6):
        s = standoff - (standoff - min_standoff) * k / 5.0
        wr = obj_h - (wr_to_ee + s) * u
        if clear_of_trunk(wr, pitch) and np.linalg.norm(wr - shoulder_h) >= ARM_FOLD_M + 0.05:
            return wr
    return lift_clear(obj_h - (wr_to_ee + min_standoff) * u, pitch)


def circle_world(circle: SearchCircle, p_base: np.ndarray, yaw: float) -> np.ndarray:
    """The allowed arc B → A of the search circle in the world [m] (N, 3)."""
    angles = np.linspace(-circle.limit, circle.limit, CIRCLE_POINTS)
    return np.array([h_to_world(circle.point(a), p_base, yaw) for a in angles])
