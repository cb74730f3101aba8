"""The grasp near the floor: which heights crouch instead of pitching, and the walk-in distance
from which the crouched, dipped reach works."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sag_app.mission.context import ArmGeometry
from sag_app.mission.crouch import (
    CROUCH_DIP_MAX,
    CROUCH_M,
    STAND_HEIGHT_M,
    crouch_reach,
    needs_crouch,
    reachable,
)
from sag_app.mission.geometry import DIP_STEP
from sag_app.mission.params import MissionParams
from sag_app.robot.model import load_robot
from sag_app.scenario import load_scenario
from sag_app.sim.world import build_world


@pytest.fixture(scope="module")
def shoulder_b() -> np.ndarray:
    scenario = load_scenario("sag_bottle")
    return ArmGeometry.of(load_robot(build_world(scenario.world, 0.001))).shoulder_b


@pytest.mark.parametrize("z", [0.04, 0.1, 0.2, 0.3])
def test_a_grasp_below_the_pitched_reach_crouches(shoulder_b: np.ndarray, z: float) -> None:
    assert needs_crouch(z, shoulder_b, MissionParams())


@pytest.mark.parametrize("z", [0.34, 0.45, 0.65, 1.0, 1.2])
def test_the_seats_and_shelves_keep_the_papers_grasp(shoulder_b: np.ndarray, z: float) -> None:
    """A bottle on a 0.3-0.9 m seat, a can on a 0.3 m crate, a box on a 1.1 m shelf."""
    assert not needs_crouch(z, shoulder_b, MissionParams())


@pytest.mark.parametrize("z", [0.04, 0.09, 0.15, 0.25, 0.33])
def test_the_walk_in_distance_leaves_the_reach_dips_that_work(
    shoulder_b: np.ndarray, z: float
) -> None:
    d = crouch_reach(z, shoulder_b, MissionParams().wr_to_ee)
    obj = np.array([shoulder_b[0] + d, 0.0, z - (STAND_HEIGHT_M - CROUCH_M)])
    dips = [k * DIP_STEP for k in range(int(CROUCH_DIP_MAX / DIP_STEP) + 1)]
    works = [dip for dip in dips if reachable(obj, shoulder_b, 0.0, 0.288, dip)]
    assert len(works) >= 3, (d, [round(math.degrees(w)) for w in works])
    for miss in (-0.02, 0.02):  # the walk's tolerance is 3 cm: a dip still works 2 cm off
        off = obj + np.array([miss, 0.0, 0.0])
        assert any(reachable(off, shoulder_b, 0.0, 0.288, dip) for dip in dips)
