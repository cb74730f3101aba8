"""What the mission decides from what it senses: grasp depth, lift, the Approach's side and
offset."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sag_app.mission.geometry import SearchCircle
from sag_app.mission.sensed import (
    FINGER_BEYOND_EE_M,
    FINGER_HALF_M,
    PALM_HALF_M,
    SUPPORT_MARGIN_M,
    circle_offset_deg,
    front_side,
    grasp_floor,
    lift_for_grasp_height,
    measured_radius,
    radius_from_width,
    surface_to_axis,
)
from sag_app.vision.detector import Detection, DetectionStatus

BOUNDS = (0.015, 0.06)


def _det(width_n: float, depth: float, border: bool = False, ok: bool = True) -> Detection:
    status = DetectionStatus.OK if ok else DetectionStatus.NO_BLOB
    return Detection(0.0, status, touches_border=border, depth=depth, width_n=width_n)


def test_radius_is_half_the_apparent_width_clipped() -> None:
    assert radius_from_width(0.07, 1.0, BOUNDS) == pytest.approx(0.035)
    assert radius_from_width(1.0, 1.0, BOUNDS) == BOUNDS[1]
    assert radius_from_width(0.0, 1.0, BOUNDS) == BOUNDS[0]


def test_measured_radius_skips_clipped_and_unusable_frames() -> None:
    dets = [_det(0.14, 0.5), _det(0.02, 0.5, border=True), _det(0.5, 0.5, ok=False)]
    assert measured_radius(dets, BOUNDS) == pytest.approx(0.035)
    assert measured_radius([_det(0.02, 0.5, border=True)], BOUNDS) is None
    assert surface_to_axis(0.035) == pytest.approx(0.035 * math.sqrt(3.0) / 2.0)


def test_lift_grows_with_the_grasp_height() -> None:
    lo, hi = 0.25, 0.35
    assert lift_for_grasp_height(-0.8, (lo, hi)) == lo  # a low stool
    assert lift_for_grasp_height(0.1, (lo, hi)) == hi  # a hand at shoulder height
    assert lift_for_grasp_height(-0.3, (lo, hi)) == pytest.approx(0.5 * (lo + hi))


def test_circle_offset_grows_with_the_object_height() -> None:
    """40° for an object on a low seat, 70° for one in a hand at shoulder height."""
    assert circle_offset_deg(-0.7, 40.0, 70.0) == 40.0  # a 0.3 m seat
    assert circle_offset_deg(0.05, 40.0, 70.0) == 70.0  # a hand
    assert circle_offset_deg(-0.3, 40.0, 70.0) == pytest.approx(55.0)
    assert circle_offset_deg(-0.3, 40.0, 40.0) == 40.0  # one offset for every height


def test_the_grasp_floor_keeps_the_palm_and_the_finger_tips_off_the_support() -> None:
    """Level: the palm's lower edge is the hand's lowest point; steep: the finger tips."""
    assert grasp_floor(0.75, 0.0) == pytest.approx(0.75 + PALM_HALF_M + SUPPORT_MARGIN_M)
    steep = math.radians(40.0)
    tips = FINGER_HALF_M * math.cos(steep) + FINGER_BEYOND_EE_M * math.sin(steep)
    assert grasp_floor(0.75, steep) == pytest.approx(0.75 + tips + SUPPORT_MARGIN_M)
    assert grasp_floor(0.0, -0.2) == grasp_floor(0.0, 0.0)  # an upward approach: as level


def test_front_side_and_the_latched_limit_on_the_forbidden_arc() -> None:
    assert front_side(0.5) == -1.0 and front_side(0.0) == -1.0 and front_side(-0.5) == 1.0
    circle = SearchCircle(np.zeros(3), 0.28, math.radians(125.0))
    behind_left = np.array([-2.0, 0.05, 0.0])  # 178.6°: beyond A, nearer A than B
    assert circle.angle_towards(behind_left) == pytest.approx(circle.limit)
    assert circle.angle_towards(behind_left, side=-1.0) == pytest.approx(-circle.limit)
    ahead = np.array([2.0, 0.0, 0.0])
    assert circle.angle_towards(ahead, side=-1.0) == pytest.approx(0.0)  # inside: the bearing


def test_the_grasp_height_is_lifted_to_the_floor_over_a_measured_support() -> None:
    """``grasp_below_centre`` under the estimate, but the fingers clear of the blob's lower
    edge: a mug on a 0.884 m table, the base 0.5 m up; a bottle's grasp is far above it."""
    from sag_app.mission.context import ArmGeometry, MissionContext
    from sag_app.mission.grasp import grasp_height
    from sag_app.mission.params import MissionParams

    p = MissionParams()
    geometry = ArmGeometry(np.zeros(3), np.array([0, 1, 2]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(p, geometry)
    mug_h = 0.884 + 0.0475 - 0.5  # the mug's centre in H
    assert grasp_height(ctx, mug_h, 0.5) == pytest.approx(mug_h - p.grasp_below_centre)
    ctx.tracker.low_z = 0.884
    floor_h = grasp_floor(0.884, 0.3) - 0.5
    assert floor_h > mug_h - p.grasp_below_centre
    assert grasp_height(ctx, mug_h, 0.5, 0.3) == pytest.approx(floor_h)
    bottle_h = 0.884 + 0.1175 - 0.5
    assert grasp_height(ctx, bottle_h, 0.5, 0.3) == pytest.approx(bottle_h - p.grasp_below_centre)
