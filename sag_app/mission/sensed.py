"""Mission numbers the robot decides from what it senses, where a scenario used to set them.

Each function takes measured quantities only (the camera's detections, joint kinematics), never
the world's ground truth:

* the grasp depth: the object's radius from its apparent width in the depth image;
* the gripper's opening for the reach: that width with a margin, within the stroke;
* the lift: from how high the hand closed on the object, relative to the shoulder;
* the Approach's circle offset: from how high the object is, relative to the shoulder;
* the grasp's lowest height: clear of the object's support, from the blob's lower edge;
* the side of the Approach's wrist point on its circle: from the object's bearing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np

from sag_app.vision.detector import Detection

#: the median depth of a cylinder's visible half lies (sqrt(3)/2) r in front of its axis
SURFACE_TO_AXIS_PER_RADIUS = math.sqrt(3.0) / 2.0
#: the lift and the circle offset grow from their low values for a height this far below the
#: shoulder [m] to their level ones at the shoulder's height and above (:func:`_towards_shoulder`)
LOW_BELOW_SHOULDER_M = 0.6


def radius_from_width(width_n: float, depth: float, bounds: tuple[float, float]) -> float:
    """A cylinder's radius [m] from its silhouette: half the bbox width (normalised image
    coordinates, ``width_n``) times the median depth ``depth`` [m], clipped to ``bounds``.

    The silhouette of a cylinder of radius r whose axis is Z_a away is 2 r / sqrt(1 - (r/Z_a)²)
    wide at Z_a; the median depth Z is (sqrt(3)/2) r nearer. Both corrections are below 2 %
    from 0.3 m out for r ≤ 5 cm, so r = width_n Z / 2.
    """
    lo, hi = bounds
    return float(min(hi, max(lo, 0.5 * width_n * depth)))


def measured_radius(detections: Iterable[Detection], bounds: tuple[float, float]) -> float | None:
    """The median radius over the usable ``detections`` that do not touch the image border
    (a clipped blob is narrower than the object), or None if there is none."""
    radii = [
        radius_from_width(d.width_n, d.depth, bounds)
        for d in detections
        if d.visible and not d.touches_border and math.isfinite(d.width_n * d.depth)
    ]
    return float(np.median(radii)) if radii else None


#: the open pads keep this much clear of the measured object on each side [m] ...
OPENING_MARGIN_M = 0.01
#: ... within the gripper's stroke (models/robot.xml: two fingers, 0..0.0425 m each) [m]
GRIPPER_STROKE_M = 0.085


def grasp_opening(width_m: float | None) -> float:
    """The pads' opening [m] for the reach onto an object ``width_m`` wide (measured from the
    depth image; None: not measured): the width with :data:`OPENING_MARGIN_M` on each side,
    within the stroke (the whole stroke when the width is unknown or too wide)."""
    if width_m is None or not math.isfinite(width_m):
        return GRIPPER_STROKE_M
    return float(min(GRIPPER_STROKE_M, width_m + 2.0 * OPENING_MARGIN_M))


def _clear(detections: Iterable[Detection], value: Callable[[Detection], float]) -> list[float]:
    """``value`` of each usable detection off the image border, where it is finite."""
    values = (value(d) for d in detections if d.visible and not d.touches_border)
    return [v for v in values if math.isfinite(v)]


def measured_width(detections: Iterable[Detection]) -> float | None:
    """The object's width [m]: the median over the usable ``detections`` off the image border
    of the mask's width times its depth over the focal length (None if there is none)."""
    widths = _clear(detections, lambda d: d.width_n * d.depth)
    return float(np.median(widths)) if widths else None


def measured_height(detections: Iterable[Detection]) -> float | None:
    """The object's height [m]: the median over the usable ``detections`` off the image border
    of the blob's upper edge's height less its lower edge's (None if none has both edges)."""
    heights = _clear(detections, lambda d: d.z_top_w - d.z_low_w)
    return float(np.median(heights)) if heights else None


def measured_face_yaw(detections: Iterable[Detection]) -> float | None:
    """The yaw of the object's faces in the world [rad], in ``[-pi/4, pi/4)``: the mean, modulo
    a quarter turn, over the usable ``detections`` off the image border (None if none has it)."""
    yaws = np.array(_clear(detections, lambda d: d.face_yaw_w))
    if not yaws.size:
        return None
    return float(0.25 * math.atan2(np.sin(4.0 * yaws).mean(), np.cos(4.0 * yaws).mean()))


def surface_to_axis(radius: float) -> float:
    """How far behind the detected (median-depth) point a cylinder's axis lies [m]."""
    return SURFACE_TO_AXIS_PER_RADIUS * radius


def lift_for_grasp_height(dz_shoulder: float, bounds: tuple[float, float]) -> float:
    """The carry's lift [m] for a grasp ``dz_shoulder`` [m] above (negative: below) the
    shoulder, from the measured end-effector at the close.

    Taken at shoulder height (from a hand), the soft Shelbow holds the payload with the arm
    stretched up and the hand sinks when the holder lets go: lift more. Taken low (a stool),
    the arm starts folded and the object clears its support with less. Linear in between.
    """
    lo, hi = bounds
    return float(lo + (hi - lo) * _towards_shoulder(dz_shoulder))


def circle_offset_deg(dz_shoulder: float, low_deg: float, level_deg: float) -> float:
    """The Approach's wrist point's offset on its circle [deg] for an object ``dz_shoulder``
    [m] above (negative: below) the shoulder, from its estimated position.

    Level with the shoulder (a bottle in a hand, which may be thrown), ``level_deg`` bends J6
    across the line of sight far enough that J5 and J6 together move the image up at the
    wrist's rated speed, and a throw goes up first. ``LOW_BELOW_SHOULDER_M`` below it and
    lower (a low seat), ``low_deg``: the Grasp lowers the wrist point from the circle to the
    object, and from the larger offset the Shelbow takes J2 to its limit on the way down.
    Linear in between.
    """
    return float(low_deg + (level_deg - low_deg) * _towards_shoulder(dz_shoulder))


def _towards_shoulder(dz_shoulder: float) -> float:
    """0 for a height ``LOW_BELOW_SHOULDER_M`` or more below the shoulder, 1 at its
    height and above, linear in between."""
    s = (dz_shoulder + LOW_BELOW_SHOULDER_M) / LOW_BELOW_SHOULDER_M
    return min(1.0, max(0.0, s))


def front_side(bearing: float) -> float:
    """The side of an object's bearing [rad] that faces the front: -1 (right) for an object on
    the left or straight ahead, +1 (left) for one on the right. An offset that way keeps the
    wrist point off the forbidden arc behind the arm."""
    return -1.0 if bearing >= 0.0 else 1.0


#: the hand's lowest parts, from models/robot.xml (the roll feature keeps the fingers' closing
#: direction level, so these extents are vertical for a level approach) [m]: the fingers reach
#: this far below the gripper's axis (their boxes' half-width) ...
FINGER_HALF_M = 0.011
#: ... and this far beyond the end-effector (the pads' centre) along the approach ...
FINGER_BEYOND_EE_M = 0.03
#: ... the palm (the gripper's body) this far below the axis ...
PALM_HALF_M = 0.03
#: ... its front face this far behind the end-effector
PALM_BEHIND_EE_M = 0.04
#: the hand keeps at least this far above the support [m]: the open-loop reach's joint path
#: carried the end-effector 1.2 cm below the lower of its two ends (the soft Shelbow under the
#: arm's weight; a mug on a 0.88 m table in the room sweep), so 1 cm more than that
SUPPORT_MARGIN_M = 0.022


def grasp_floor(support_z: float, dip: float) -> float:
    """The lowest end-effector height [m] for a grasp whose approach dips ``dip`` [rad] below
    the horizontal onto an object standing on a support whose top is at ``support_z`` [m]
    (the measured lower edge of the object's blob): the hand's lowest point, the palm's lower
    front edge for a level approach, the finger tips (carried lower by the dip) for a steep
    one, stays :data:`SUPPORT_MARGIN_M` above it. A grasp at the centre of a 0.095 m mug less
    2 cm puts the palm on the table."""
    c, s = math.cos(max(0.0, dip)), math.sin(max(0.0, dip))
    below = max(FINGER_HALF_M * c + FINGER_BEYOND_EE_M * s, PALM_HALF_M * c - PALM_BEHIND_EE_M * s)
    return support_z + below + SUPPORT_MARGIN_M
