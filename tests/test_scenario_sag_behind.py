"""A bottle straight behind the robot: the wrist's arc ahead does not see it, the end-effector's
backward scan at A does, before the base turns; then Approach, Grasp and Carry as usual."""

from __future__ import annotations

from pathlib import Path

import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'

#: the Search's arc ahead ends here and the backward scan at A starts (measured) [s]
ARC_END_S = 9.8
#: the Search's home posture after the B scan ends here, the turn starts (measured) [s]
SCANS_END_S = 20.5


def test_sag_behind_is_grasped(tmp_path: Path) -> None:
    scenario = load_scenario("sag_behind", vision_overrides())
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False and m["qp_failures"] == 0
    assert m["success"] is True, m["phases"]
    # the run waits for the root's own verdict after the carry's sensed hold
    assert m["failure"] is None and m["tree_status"] == "SUCCESS"
    names = [p["name"] for p in m["phases"]]
    assert names[:3] == ["Search", "Approach", "Grasp"] and names[-1] == "Finish", names
    # nothing was seen by the arc ahead: the backward scan at A found it, before the turn
    assert ARC_END_S < m["phases"][0]["t_end"] < SCANS_END_S
    later_searches = [p for p in m["phases"][1:] if p["name"] == "Search"]
    assert all(p["t_end"] - p["t_start"] < 2.0 for p in later_searches)  # re-acquired at once
    assert m["max_lift_m"] >= 0.10 and m["time_to_grasp_s"] < 120.0
