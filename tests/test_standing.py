"""The ``standing`` keyframe: every run starts from the robot at rest on the floor."""

from __future__ import annotations

import tempfile
from pathlib import Path

import mujoco
import numpy as np
import pytest

from sag_app.app import RunOptions, assemble
from sag_app.robot.model import ROBOT_XML, STANDING_KEY
from sag_app.robot.standing import keyframe_qpos, settle
from sag_app.scenario import load_scenario


def _feet_slide_mm(from_home: bool, seconds: float = 0.3) -> float:
    """The largest horizontal displacement of a foot over ``seconds`` of ``stand`` [mm]."""
    scenario = load_scenario("stand", [f"sim.duration_s={seconds}"])
    with tempfile.TemporaryDirectory() as tmp:
        run = assemble(scenario, RunOptions(Path(tmp), record=False))
        sim = run.sim
        if from_home:
            sim.robot.set_home(sim.data)
        sim.open()
        feet = np.asarray(sim.robot.index.foot_geoms)
        start = sim.data.geom_xpos[feet, 0:2].copy()
        slide = 0.0
        for _ in range(round(seconds / sim.dt)):
            sim.step()
            moved = np.linalg.norm(sim.data.geom_xpos[feet, 0:2] - start, axis=1)
            slide = max(slide, float(moved.max()))
        sim.close()
    return slide * 1e3


def test_a_run_starts_standing_and_its_feet_stay_put() -> None:
    assert _feet_slide_mm(from_home=False) < 0.5
    assert _feet_slide_mm(from_home=True) > 3.0  # the drop from home the keyframe spares


def test_the_standing_keyframe_is_what_the_stand_settles_to() -> None:
    """The keyframe is ``python -m sag_app.robot.standing``'s print: re-print it when the stand
    (the legs, the trunk controller, the estimator) moves it."""
    now = settle()
    keyed = mujoco.MjModel.from_xml_path(str(ROBOT_XML)).key(STANDING_KEY).qpos
    assert np.abs(now - keyed).max() < 1e-4, keyframe_qpos(now)


def test_the_keyframe_print_parses_back() -> None:
    qpos = np.linspace(-1.0, 1.0, 28)
    values = [float(v) for v in keyframe_qpos(qpos).split()]
    assert values == pytest.approx(qpos, abs=5e-7)
