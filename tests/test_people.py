"""People hold the bottle by weld, throw it ballistically, catch it, and let go on a squeeze."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from sag_app.app import RunOptions, assemble
from sag_app.errors import ConfigError
from sag_app.scenario import load_scenario
from sag_app.sim.people import FlightSight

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


@pytest.mark.parametrize(
    ("distance", "sweep_deg", "rate_lo", "rate_hi"),
    [(1.0, 90.0, 2.1, 2.3), (3.0, 36.87, 0.30, 0.36), (10.0, 11.42, 0.0, 0.0)],
)
def test_flight_sight_needs_a_faster_camera_for_a_nearer_flight(
    distance: float, sweep_deg: float, rate_lo: float, rate_hi: float
) -> None:
    """A bottle crossing 2 m in front of the camera in 0.5 s: the line of sight sweeps
    2 atan(1 / d); beyond the ±27.5° half field of view a camera must turn: at 1 m, 2.19 rad/s
    (a direct computation of max_t (theta(t) - 27.5°) / t), beyond the wrist's 1.22 rad/s."""
    camera = '<camera name="c" fovy="42.5" resolution="640 480"/>'
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{camera}</worldbody></mujoco>")
    data = mujoco.MjData(model)
    sight = FlightSight(model, 0)
    assert np.degrees(sight.hfov) == pytest.approx(27.5, abs=0.1)
    ts = np.linspace(0.0, 0.5, 501)
    sight.start(data, np.array([distance, -1.0, 0.0]), 0.0)
    for t in ts[1:]:
        sight.update(data, np.array([distance, -1.0 + 4.0 * t, 0.0]), float(t))
    assert np.degrees(sight.sweep) == pytest.approx(sweep_deg, abs=0.05)
    assert rate_lo <= sight.required_rate <= rate_hi


def test_flight_sight_counts_the_smaller_vertical_field_of_view() -> None:
    """A bottle rising 2 m in 0.5 s, 3 m in front: the elevation sweeps 2 atan(1 / 3) = 36.9°,
    beyond the ±21.25° vertical half field of view, while the same crossing sideways stays
    within the ±27.5° horizontal one for longer: the vertical one asks for the faster turn,
    max_t (e(t) - 21.25°) / t = 0.545 rad/s (direct computation), against 0.327 sideways."""
    camera = '<camera name="c" fovy="42.5" resolution="640 480"/>'
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{camera}</worldbody></mujoco>")
    data = mujoco.MjData(model)
    rates = []
    for axis in (1, 2):  # across, up
        sight = FlightSight(model, 0)
        start = np.array([3.0, 0.0, 0.0])
        start[axis] = -1.0
        sight.start(data, start, 0.0)
        for t in np.linspace(0.0, 0.5, 501)[1:]:
            p = start.copy()
            p[axis] += 4.0 * t
            sight.update(data, p, float(t))
        assert np.degrees(sight.sweep) == pytest.approx(36.87, abs=0.05)
        rates.append(sight.required_rate)
    assert 0.30 <= rates[0] <= 0.36
    assert 0.52 <= rates[1] <= 0.57


def test_flight_sight_waits_for_the_cameras_reaction() -> None:
    """The crossing at 3 m with a camera that reacts 0.1 s after the release: the excess over
    the half field of view is turned in 0.1 s less, max_t (theta(t) - 27.5°) / (t - 0.1) =
    0.409 rad/s (direct computation), against 0.327 for an instant reaction."""
    camera = '<camera name="c" fovy="42.5" resolution="640 480"/>'
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{camera}</worldbody></mujoco>")
    data = mujoco.MjData(model)
    sight = FlightSight(model, 0, reaction_s=0.1)
    sight.start(data, np.array([3.0, -1.0, 0.0]), 0.0)
    for t in np.linspace(0.0, 0.5, 501)[1:]:
        sight.update(data, np.array([3.0, -1.0 + 4.0 * t, 0.0]), float(t))
    assert 0.39 <= sight.required_rate <= 0.43


def _least_rate_by_pairs(t: np.ndarray, angle: np.ndarray, half: float) -> float:
    """The least rate of a 1-D camera that starts on ``angle[0]`` and keeps every sample within
    ``half`` of it, written as the pairwise bound: over every s < t, the gap the camera must
    close between the field of view around the line of sight at s and that at t, over t - s."""
    lo, hi = angle - half, angle + half
    lo[0] = hi[0] = angle[0]  # it starts centred
    dt = t[None, :] - t[:, None]
    later = dt > 0
    gap = np.maximum(lo[None, :] - hi[:, None], lo[:, None] - hi[None, :])
    return float(np.max(np.where(later, gap / np.where(later, dt, 1.0), 0.0)))


def test_flight_sight_follows_a_line_of_sight_that_turns_back() -> None:
    """A lob 3 m in front of the camera whose line of sight rises to 45° in 0.6 s, then falls to
    -45° in 0.3 s: from the top the camera must come down past the fall, 47.5° in 0.3 s
    (2.76 rad/s), while the excess over the ±21.25° view from the start asks for only
    (45° - 21.25°) / 0.6 s = 0.69 rad/s. The requirement equals the pairwise bound."""
    camera = '<camera name="c" fovy="42.5" resolution="640 480"/>'
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{camera}</worldbody></mujoco>")
    data = mujoco.MjData(model)
    sight = FlightSight(model, 0)
    ts = np.linspace(0.0, 0.9, 901)
    elevation = np.where(ts <= 0.6, ts / 0.6 * np.pi / 4, np.pi / 4 - (ts - 0.6) / 0.3 * np.pi / 2)
    sight.start(data, np.array([3.0, 0.0, 0.0]), 0.0)
    for t, e in zip(ts[1:], elevation[1:], strict=True):
        sight.update(data, np.array([3.0, 0.0, 3.0 * np.tan(e)]), float(t))
    rising = float(np.max((np.abs(elevation) - sight.vfov)[1:] / ts[1:]))
    assert rising == pytest.approx(0.69, abs=0.01)
    expected = _least_rate_by_pairs(ts, elevation, sight.vfov)
    assert expected == pytest.approx(2.76, abs=0.02)
    assert sight.required_rate == pytest.approx(expected, abs=2e-3)
