"""The bottle hidden behind a tall cabinet: the Search scans the full circle, walks to a new
vantage point, finds the bottle, and the Approach goes around the cabinet to grasp it, the
camera kept out of the cabinet's shadow."""

from __future__ import annotations

from pathlib import Path

import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'


def test_a_moving_search_finds_the_hidden_bottle_and_grasps_it_around_the_cabinet(
    tmp_path: Path,
) -> None:
    scenario = load_scenario("hidden_behind", ["sim.duration_s=104", *vision_overrides()])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False and m["qp_failures"] == 0
    first = m["phases"][0]
    # nothing seen from the start: two scan passes (~30 s each), then the walk to a vantage
    assert first["name"] == "Search" and first["t_end"] > 50.0
    assert m["collided_s"] is None, m["collisions"]  # never touched the cabinet
    # one Approach: the wrist point on the side of the bearing the cabinet leaves in sight
    # (offset into its shadow, the bottle was lost twice while centred in the image)
    assert [p["name"] for p in m["phases"]].count("Approach") == 1, m["phases"]
    # held from 99.6 s (measured); every mission scenario's bound is 120 s
    assert m["success"] is True, m["phases"]
    assert m["time_to_grasp_s"] < 101.5  # and held 2 s: the success needs 104 s of sim
