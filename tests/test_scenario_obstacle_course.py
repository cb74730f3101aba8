"""A box between the robot and the bottle: the robot maps it from its depth images, walks
around it to a clear stance and grasps the bottle without touching the box."""

from __future__ import annotations

from pathlib import Path

import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'


def test_the_robot_walks_around_the_box_and_grasps_without_touching_it(tmp_path: Path) -> None:
    scenario = load_scenario("obstacle_course", ["sim.duration_s=45", *vision_overrides()])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False and m["qp_failures"] == 0
    assert m["success"] is True, m["phases"]
    names = [p["name"] for p in m["phases"]]
    assert names == ["Search", "Approach", "Grasp", "Finish"]  # one Approach: no loss
    assert m["collided_s"] is None, m["collisions"]  # ground truth: no body touched the box
    assert m["obstacle_map"]["occupied_cells"] > 50  # the box (0.6 m x 0.6 m) is in the map
    # held at 31.9 s (measured); the bound is 150 s
    assert m["time_to_grasp_s"] < 60.0
    assert (tmp_path / "mission.png").is_file()
