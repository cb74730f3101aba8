"""The main mission, paper IV-B: search, approach and grasp a bottle the camera cannot see."""

from __future__ import annotations

from pathlib import Path

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

PHASES = ["Search", "Approach", "Grasp", "Finish"]


def test_sag_bottle_grasps_the_bottle_by_friction(tmp_path: Path) -> None:
    scenario = load_scenario("sag_bottle", ["sim.duration_s=45"])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False
    assert m["success"] is True, m["phases"]  # lifted >= 10 cm, held 2 s by the pads
    phases = [p["name"] for p in m["phases"]]  # type: ignore[attr-defined]
    assert phases[-len(PHASES) :] == PHASES and phases[0] == "Search"
    assert m["time_to_grasp_s"] is not None and m["time_to_grasp_s"] < 45.0  # type: ignore[operator]
    assert m["max_lift_m"] >= 0.10  # type: ignore[operator]
