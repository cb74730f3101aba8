"""A bottle on a low stool (seat 0.35 m): the paper's Grasp with eq. 14's base
pitch in full (at the legs' limit) and the wrist point at the object's height reaches it.
One run, one test of everything it shows (two tests of one module fixture each ran it under
``--dist worksteal``, one per worker)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'


def test_sag_low_scenario_is_the_low_seat() -> None:
    scenario = load_scenario("sag_low")
    assert scenario.world.stool.height == pytest.approx(0.35)
    assert scenario.world.bottle.on_stool


def test_sag_low_grasps_and_lifts_the_bottle_through_the_phases_in_order(tmp_path: Path) -> None:
    scenario = load_scenario("sag_low", vision_overrides())
    m: dict[str, Any] = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False and m["qp_failures"] == 0
    assert m["success"] is True, (m["phases"], m["grasp_events"])
    assert m["failure"] is None
    # the robot's own verdict: the root succeeds after the carry's 2 s sensed hold, and the run
    # waits for it
    assert m["tree_status"] == "SUCCESS"
    assert m["grasp_events"][-1]["event"] == "held"
    assert m["max_lift_m"] >= 0.10
    assert m["time_to_grasp_s"] < 120.0
    # the run ends mission.end_after_success_s (3 s) after the 2 s hold completed, or later,
    # once the root has succeeded
    assert m["sim_time_s"] >= m["time_to_grasp_s"] + 2.0 + 3.0 - 0.01
    names = [p["name"] for p in m["phases"]]
    assert names == ["Search", "Approach", "Grasp", "Finish"], m["phases"]
    starts = [p["t_start"] for p in m["phases"]]
    assert starts == sorted(starts)
    assert [e["event"] for e in m["grasp_events"]] == ["held"]  # the first grasp held
