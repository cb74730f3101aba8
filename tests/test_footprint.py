"""Footprints on the floor: rectangles and discs overlap exactly when their interiors do."""

from __future__ import annotations

import math

import pytest

from sag_app.sim.footprint import Disc, Rect, overlap

UNIT = Rect((0.0, 0.0), (0.5, 0.5))


@pytest.mark.parametrize(
    ("other", "expected"),
    [
        (Rect((0.9, 0.0), (0.5, 0.5)), True),
        (Rect((1.0, 0.0), (0.5, 0.5)), False),  # touching along an edge
        (Rect((1.2, 1.2), (0.5, 0.5)), False),
        (Rect((1.2, 1.2), (0.5, 0.5), math.pi / 4), False),  # turned: an edge faces a corner
        (Rect((1.05, 0.0), (0.5, 0.5), math.pi / 4), True),  # turned: a corner reaches in
        (Rect((0.0, 0.0), (3.0, 0.01), 1.0), True),  # a thin bar across it
        (Rect((1.3, 0.0), (0.1, 2.0), 0.3), False),  # their bounding boxes overlap
    ],
)
def test_rectangles(other: Rect, expected: bool) -> None:
    assert overlap(UNIT, other) is expected
    assert overlap(other, UNIT) is expected


@pytest.mark.parametrize(
    ("disc", "expected"),
    [
        (Disc((0.7, 0.0), 0.25), True),
        (Disc((0.75, 0.0), 0.25), False),  # touching an edge
        (Disc((0.7, 0.7), 0.25), False),  # off a corner: 0.28 m from it
        (Disc((0.65, 0.65), 0.25), True),
        (Disc((0.0, 0.0), 0.1), True),  # inside
    ],
)
def test_rectangle_and_disc(disc: Disc, expected: bool) -> None:
    assert overlap(UNIT, disc) is expected
    assert overlap(disc, UNIT) is expected
    turned = Rect((0.0, 0.0), (0.5, 0.5), math.pi / 2)  # a square turned onto itself
    assert overlap(turned, disc) is expected


def test_discs() -> None:
    assert overlap(Disc((0.0, 0.0), 0.2), Disc((0.39, 0.0), 0.2))
    assert not overlap(Disc((0.0, 0.0), 0.2), Disc((0.4, 0.0), 0.2))


def test_corners_turn_with_the_yaw() -> None:
    corners = Rect((1.0, 2.0), (0.5, 0.25), math.pi / 2).corners()
    assert corners[0] == pytest.approx((0.75, 2.5))
