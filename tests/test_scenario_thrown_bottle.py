"""Paper IV-C: the bottle flies between two people; the camera keeps it in view, then the robot
takes it from the catcher's hand (he lets go once the pads squeeze it)."""

from __future__ import annotations

from pathlib import Path

import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.scenario import load_scenario

pytestmark = pytest.mark.slow  # full closed-loop scenarios: deselect with -m 'not slow'


@pytest.mark.parametrize(
    ("name", "thrower", "catcher"),
    [("thrown_bottle", "alice", "bob"), ("thrown_bottle_left", "bob", "alice")],
)
def test_thrown_bottle_is_tracked_in_flight_and_taken_from_the_hand(
    tmp_path: Path, name: str, thrower: str, catcher: str
) -> None:
    """Either way round: the bottle is found in the thrower's hand before the throw (4 s),
    kept in view in flight, and taken from the catcher's hand."""
    scenario = load_scenario(name, ["sim.duration_s=45", *vision_overrides()])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False
    flight = m["flight_s"]
    assert flight is not None and 0.6 <= flight <= 0.9  # type: ignore[operator]
    assert m["phases"][0]["t_end"] < 4.0  # type: ignore[index]
    assert m["in_fov_fraction_flight"] >= 0.9  # type: ignore[operator]
    assert m["flight_within_reach"] is True  # the wrist's rated speed can follow this flight
    events = [e for _, e in m["people_events"]]  # type: ignore[attr-defined]
    assert events[0].startswith(f"{thrower} throws") and f"{catcher} catches" in events
    assert f"{catcher} lets go (handover)" in events
    assert m["success"] is True, m["phases"]
    assert [p["name"] for p in m["phases"]][:3] == ["Search", "Approach", "Grasp"]  # type: ignore[attr-defined]
