"""The main mission, paper IV-B: search, approach and grasp a bottle the camera cannot see,
checked against its golden metrics (``tests/data/golden/sag_bottle.json``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'

GOLDEN = Path(__file__).parent / "data" / "golden" / "sag_bottle.json"


def test_sag_bottle_grasps_the_bottle_by_friction_as_recorded(tmp_path: Path) -> None:
    golden = json.loads(GOLDEN.read_text())
    scenario = load_scenario("sag_bottle", [*golden["overrides"], *vision_overrides()])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    phases = m["phases"]
    measured = {
        **m,
        "phase_names": [p["name"] for p in phases],
        "phase_starts_s": [p["t_start"] for p in phases],
    }
    for key, want in golden["exact"].items():
        assert measured[key] == want, (key, measured[key], phases)
    for key, (want, tol) in golden["close"].items():
        got = np.asarray(measured[key], dtype=float)
        assert got.shape == np.shape(want), (key, got)
        assert np.all(np.abs(got - np.asarray(want)) <= tol), (key, got.tolist(), want, tol)
    assert m["max_lift_m"] >= 0.10  # lifted >= 10 cm, held 2 s by the pads: success
    # the run ends mission.end_after_success_s (3 s) after the 2 s hold completed, or later,
    # once the root has succeeded (the robot's own verdict, after the carry's sensed hold)
    assert m["sim_time_s"] >= m["time_to_grasp_s"] + 2.0 + 3.0 - 0.01
    assert m["tree_status"] == "SUCCESS"
