"""People hold the bottle by weld, throw it ballistically, catch it, and let go on a squeeze."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sag_app.app import RunOptions, assemble
from sag_app.errors import ConfigError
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


RELOCATE = [
    "world.stool={pos=[2.4, 0.9], height=0.55}",
    "world.second_stool={enabled=true, pos=[2.0, -0.8], height=0.55}",
    "world.people=[{name='carol', pos=[3.1, 1.1], hand=[2.9, 1.0, 1.0]}]",
    "camera.enabled=false",
]


def test_relocation_takes_hides_and_puts_the_bottle_on_the_second_stool(tmp_path: Path) -> None:
    move = "world.relocate={enabled=true, by='carol', trigger_distance_m=5.0, hide_s=1.0,"
    move += " path=[[3.0, 1.65, 1.0], [3.4, 1.2, 1.0]], hand_speed_mps=1.0}"
    run = assemble(load_scenario("settle", [*RELOCATE, move]), RunOptions(tmp_path, record=False))
    bottle = run.sim.model.body("bottle").id
    at_hide: list[np.ndarray] = []
    for _ in range(9000):
        run.sim.step()
        r = run.people.relocation  # type: ignore[union-attr]
        if r is not None and r.hidden is not None and r.hidden[1] is None:
            at_hide.append(run.sim.data.xpos[bottle].copy())
    r = run.people.relocation  # type: ignore[union-attr]
    assert r is not None and r.started_t == pytest.approx(0.0, abs=2e-3)  # 2.6 m < 5 m at once
    assert r.hidden is not None and r.hidden[1] is not None
    assert r.hidden[1] - r.hidden[0] == pytest.approx(1.0, abs=2e-3)
    np.testing.assert_allclose(np.mean(at_hide, axis=0), [3.4, 1.2, 1.0 - 0.17], atol=0.02)
    assert r.placed_t is not None and run.people.holder is None  # type: ignore[union-attr]
    events = [e for _, e in run.people.events]  # type: ignore[union-attr]
    assert events == [
        "carol reaches for the bottle",
        "carol takes the bottle",
        "carol hides the bottle",
        "carol puts the bottle on the second stool",
    ]
    # standing upright on the second stool's seat, at rest
    np.testing.assert_allclose(run.sim.data.xpos[bottle], [2.0, -0.8, 0.55], atol=0.01)
    assert np.linalg.norm(run.sim.data.cvel[bottle]) < 1e-2


def test_relocation_needs_a_second_stool_and_a_known_person() -> None:
    with pytest.raises(ConfigError, match="second_stool"):
        load_scenario("settle", ["world.people=[{name='carol'}]", "world.relocate.enabled=true"])
    with pytest.raises(ConfigError, match="relocate.by 'dave'"):
        load_scenario("settle", [*RELOCATE, "world.relocate={enabled=true, by='dave'}"])
