"""The base yields to the wrist: the servo's rate demand slows the walk and the turn.

The servo reports the largest commanded wrist rate over its bound (a joint held at its limit in
the direction it is asked to go does not count); the mission context turns it into a motion
scale that drops at once and recovers slowly; the leaves' walks and the trunk's capped yaw rate
are scaled by it, and a scale of 1 leaves every command as it was (the same floats).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sag_app.control.locomotion_params import TrunkParams
from sag_app.control.references import BaseReference, GaitMode
from sag_app.control.trunk import TrunkController
from sag_app.control.visual_servo import _demand_kernel
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.params import MissionParams

TICK = 0.02


def context() -> MissionContext:
    geometry = ArmGeometry(
        np.array([0.3, 0.0, 0.6]), np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13)
    )
    return MissionContext(MissionParams(), geometry)


def test_motion_scale_drops_at_once_floors_and_recovers_at_its_rate() -> None:
    ctx = context()
    ctx.yield_to_wrist(0.9, TICK)  # within the bound: untouched
    assert ctx.motion_scale == 1.0
    ctx.yield_to_wrist(2.0, TICK)  # twice the bound: half speed, at once
    assert ctx.motion_scale == pytest.approx(0.5)
    ctx.yield_to_wrist(10.0, TICK)  # far beyond: the floor
    assert ctx.motion_scale == pytest.approx(MissionParams().yield_to_wrist[0])
    for _ in range(5):  # the demand is gone: recovers at 1 per second
        ctx.yield_to_wrist(0.0, TICK)
    assert ctx.motion_scale == pytest.approx(0.25 + 5 * TICK)
    for _ in range(100):
        ctx.yield_to_wrist(0.0, TICK)
    assert ctx.motion_scale == 1.0


def test_never_slowed_when_switched_off() -> None:
    ctx = context()
    ctx.params = replace(ctx.params, yield_to_wrist=(1.0, 0.0))
    ctx.yield_to_wrist(5.0, TICK)
    assert ctx.motion_scale == 1.0


def test_demand_skips_a_joint_held_at_its_limit_in_its_direction() -> None:
    lo, hi = np.array([-np.inf, -2.0, -np.inf]), np.array([np.inf, 2.0, np.inf])
    q = np.array([0.0, 2.0, 0.0])  # J6 at its upper reference limit
    assert _demand_kernel(np.array([0.5, 3.0, -0.7]), q, lo, hi) == pytest.approx(0.7)
    assert _demand_kernel(np.array([0.5, -3.0, -0.7]), q, lo, hi) == pytest.approx(3.0)


@pytest.mark.parametrize("scale", [1.0, 0.5, 0.25])
def test_the_trunk_scales_the_capped_turn(scale: float) -> None:
    p = TrunkParams()
    trunk = TrunkController(p, 140.0, 19)
    ref = BaseReference(gait=GaitMode.TROT, heading=2.0, turn_scale=scale)
    assert trunk._yaw_rate_target(ref, trot=True) == pytest.approx(p.max_yaw_rate * scale)
    free = BaseReference(gait=GaitMode.TROT, yaw_rate=0.4, turn_scale=scale)
    assert trunk._yaw_rate_target(free, trot=True) == pytest.approx(0.4 * scale)
