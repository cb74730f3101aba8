"""The crouch before a low grasp keeps the hand over the object's support: the base goes no
lower than puts the hand's lowest point at its floor over the support, and the prepared point's
reference moves the base's vertical speed faster, so the hand keeps its height in the world."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from py_trees.common import Status
from test_grasp_geometry import SHOULDER_B, P, Port, seen, state

from sag_app.control.references import References
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.crouch import CROUCH_M, STAND_HEIGHT_M
from sag_app.mission.grasp import PitchToObject, hand_under_floor

TABLE_TOP = 0.17  # a low table's top [m]: a can on it is a crouched grasp
CAN = (1.0, 0.0, TABLE_TOP + 0.061)  # the can's centre in the world [m], 1 m ahead


def _leaf(over_floor: float) -> tuple[PitchToObject, MissionContext]:
    """The leaf, the base standing at the origin facing +x, the can on the table ahead, the
    hand level 0.3 m ahead of the shoulder, ``over_floor`` [m] over the lowest height that
    keeps it clear of the table (:func:`~sag_app.mission.sensed.grasp_floor`)."""
    geometry = ArmGeometry(SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(P, geometry)
    ctx.state = state(0.0, moving=False)
    ctx.state.q[2] = STAND_HEIGHT_M
    ctx.tracker.update(seen(0.0, CAN))
    ctx.tracker.low_z = TABLE_TOP
    leaf = PitchToObject("pitch_to_object", Port(np.array(CAN)))  # type: ignore[arg-type]
    leaf.setup(mission=ctx, refs=References())
    leaf.initialise()
    assert leaf.low_grasp() is not None  # a crouched grasp
    ctx.p_wr_h = np.array([SHOULDER_B[0] + 0.3, 0.0, 0.0])
    ctx.p_ee_h = ctx.p_wr_h + np.array([P.wr_to_ee, 0.0, 0.0])
    under = hand_under_floor(ctx, STAND_HEIGHT_M)
    assert under is not None
    lift = np.array([0.0, 0.0, under + over_floor])
    ctx.p_wr_h, ctx.p_ee_h = ctx.p_wr_h + lift, ctx.p_ee_h + lift
    assert hand_under_floor(ctx, STAND_HEIGHT_M) == pytest.approx(-over_floor)
    return leaf, ctx


def _height(leaf: PitchToObject) -> float:
    return float(leaf.owner.refs.base.height)


def test_the_base_goes_down_no_lower_than_puts_the_hand_at_its_floor() -> None:
    leaf, ctx = _leaf(0.05)  # 5 cm over its floor, far under its prepared point
    assert leaf.update() == Status.RUNNING
    assert _height(leaf) == pytest.approx(STAND_HEIGHT_M - 0.05)
    assert not leaf.at_prepared(leaf.prepare_goal())
    leaf, ctx = _leaf(-0.02)  # under it: the base stands
    leaf.update()
    assert _height(leaf) == STAND_HEIGHT_M


def test_a_hand_higher_than_the_crouch_is_deep_lets_the_base_go_all_the_way_down() -> None:
    leaf, _ = _leaf(CROUCH_M + 0.02)
    leaf.update()
    assert _height(leaf) == pytest.approx(STAND_HEIGHT_M - CROUCH_M)


def test_going_down_the_prepared_point_s_reference_keeps_up_with_the_base() -> None:
    leaf, ctx = _leaf(CROUCH_M + 0.02)
    goal = leaf.prepare_goal()
    ctx.p_wr_h = goal - np.array([0.0, 0.0, 0.2])  # the hand 0.2 m under its point
    assert ctx.state is not None
    ctx.state.v[2] = -0.1  # the base going down at 0.1 m/s
    steps = []
    for t in (0.02, 0.04):
        ctx.state = dataclasses.replace(ctx.state, t=t)
        before = ctx._wr_cmd
        leaf.update()
        if before is not None and ctx._wr_cmd is not None:
            steps.append(float(np.linalg.norm(ctx._wr_cmd - before)))
    # the reference moves at the prepare's speed plus the base's
    assert steps == [pytest.approx((P.prepare_wr_speed + 0.1) * 0.02, rel=1e-9)]
