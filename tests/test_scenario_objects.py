"""Objects of other kinds on other supports: a box on a 1.1 m shelf (the highest grasp), a can
on the floor (the lowest: the base crouches), a can on a 0.3 m crate, and the bottle on a table
behind a chair among distractors (one of its colour). The robot is told
only the target's kind and colour; it grasps the target and touches nothing else (ground
truth: no collision, no wrong object)."""

from __future__ import annotations

from pathlib import Path

import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'


def _run(name: str, duration_s: float, tmp_path: Path) -> dict:
    scenario = load_scenario(name, [f"sim.duration_s={duration_s}", *vision_overrides()])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False and m["qp_failures"] == 0
    assert m["success"] is True and m["failure"] is None, m["phases"]
    assert m["collided_s"] is None, m["collisions"]  # not the shelf, the chair, a distractor
    return m


def test_the_box_on_the_shelf_is_grasped_with_the_base_pitched_nose_up(tmp_path: Path) -> None:
    m = _run("shelf_box", 27.0, tmp_path)  # held from 23.2 s (measured)
    assert m["time_to_grasp_s"] < 25.0


def test_the_bottle_behind_the_chair_is_grasped_among_the_distractors(tmp_path: Path) -> None:
    m = _run("room_clutter", 45.0, tmp_path)  # held from 38.2 s (measured)
    assert m["obstacle_map"]["occupied_cells"] > 50  # the chair and the table are mapped
    assert m["time_to_grasp_s"] < 42.5


def test_the_can_on_the_low_crate_is_grasped(tmp_path: Path) -> None:
    m = _run("low_can", 28.0, tmp_path)  # held from 24.4 s (measured)
    assert m["time_to_grasp_s"] < 26.0


def test_the_can_on_the_floor_is_grasped_with_the_base_crouched(tmp_path: Path) -> None:
    m = _run("floor_can", 30.0, tmp_path)  # held from 25.5 s, at the first closing (measured)
    assert m["time_to_grasp_s"] < 28.0
    assert m["min_base_height_m"] < 0.40  # crouched (0.36 m), not pitched


def test_the_can_deep_on_a_low_table_is_grasped_from_the_body_s_own_front(tmp_path: Path) -> None:
    """The guard's footprint stops the walk in at the table's edge out of the crouched reach;
    its last steps on the body's front bring the can within it (with
    ``mission.obstacles.dock_front_m = none`` the run ends ``out_of_reach``, measured)."""
    m = _run("deep_can", 58.0, tmp_path)  # held from 54.3 s (measured)
    assert m["time_to_grasp_s"] < 56.0
    assert [e["event"] for e in m["grasp_events"]] == ["held"]  # no reach refused
    assert m["min_base_height_m"] < 0.40  # crouched
