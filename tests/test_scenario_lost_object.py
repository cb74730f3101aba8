"""Losing the object during the Approach: the tree goes back to Search and grasps it elsewhere."""

from __future__ import annotations

from pathlib import Path

import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'


def test_lost_object_is_searched_again_and_grasped_on_its_new_stool(tmp_path: Path) -> None:
    scenario = load_scenario("lost_object", ["sim.duration_s=64", *vision_overrides()])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False and m["qp_failures"] == 0
    assert m["success"] is True, m["phases"]
    phases = m["phases"]
    names = [p["name"] for p in phases]
    assert names[:3] == ["Search", "Approach", "Search"] and names[-2:] == ["Grasp", "Finish"]
    assert names.count("Grasp") == 1 and names[-3] == "Approach"
    # the bottle disappeared during the first Approach, and that Approach ended because of it
    first_approach = phases[1]
    hidden_from, hidden_to = m["hidden_s"]
    assert first_approach["t_start"] < hidden_from < first_approach["t_end"] < hidden_to
    assert first_approach["t_end"] - hidden_from < 3.0  # short re-acquire, then Search
    # the Approach that led to the Grasp began once the bottle was seen again (in the person's
    # hand as she carried it to the second stool: the Approach may follow it there), and the
    # Grasp once it stood on the stool
    assert phases[-3]["t_start"] > hidden_to and phases[-2]["t_start"] > m["placed_s"]
    # the requirement is a success within 120 s; the bottle is held from 60.4 s (measured)
    assert m["placed_s"] < m["time_to_grasp_s"] < 62.0
    # the empty stool, mapped from the depth while the bottle stood on it, is kept clear of:
    # no robot body touches it (nor anything else but the bottle and the floor)
    assert m["obstacle_map"]["slowed_walks"] > 0
    assert m["collided_s"] is None, m["collisions"]
