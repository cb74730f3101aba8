"""People hold the bottle by weld, throw it ballistically, catch it, and let go on a squeeze."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sag_app.app import RunOptions, assemble
from sag_app.scenario import load_scenario

PEOPLE = [
    "world.stool.enabled=false",
    "world.bottle.held_by='alice'",
    "world.people=[{name='alice', pos=[2.6, 1.3], hand=[2.4, 1.1, 1.2]},"
    " {name='bob', pos=[2.6, -1.3], hand=[2.4, -1.1, 1.2]}]",
    "camera.enabled=false",
]


def _assemble(tmp_path: Path, extra: list[str]):  # type: ignore[no-untyped-def]
    scenario = load_scenario("settle", PEOPLE + extra)
    return assemble(scenario, RunOptions(tmp_path, record=False))


def test_held_bottle_stays_in_the_hand(tmp_path: Path) -> None:
    run = _assemble(tmp_path, [])
    bottle = run.sim.model.body("bottle").id
    for _ in range(500):
        run.sim.step()
    assert run.people is not None and run.people.holder == "alice"
    np.testing.assert_allclose(run.sim.data.xpos[bottle], [2.4, 1.1, 1.2 - 0.17], atol=2e-3)


def test_throw_flies_ballistically_and_is_caught(tmp_path: Path) -> None:
    run = _assemble(tmp_path, ["world.throw={enabled=true, t_s=0.2, to='bob', flight_s=0.75}"])
    bottle = run.sim.model.body("bottle").id
    heights = []
    for _ in range(1500):
        run.sim.step()
        heights.append(run.sim.data.xpos[bottle][2])
    people = run.people
    assert people is not None and people.flight is not None
    t_release, t_catch = people.flight
    assert t_release == pytest.approx(0.2, abs=2e-3)
    assert t_catch is not None and 0.6 < t_catch - t_release < 0.8  # caught near the planned 0.75 s
    assert people.holder == "bob"
    assert max(heights) > 1.2  # an arc above both hands, not a straight slide
    np.testing.assert_allclose(run.sim.data.xpos[bottle][:2], [2.4, -1.1], atol=0.15)
