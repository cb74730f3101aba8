"""A sweep's ``[room]`` table: random rooms drawn from the plan's generator, every one a valid
world, and the shipped room sweep's ranges."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sag_app.errors import ConfigError
from sag_app.evaluation.bench import PlannedRun, plan_runs
from sag_app.evaluation.room_draw import LATERAL_M
from sag_app.evaluation.sweep import load_sweep
from sag_app.scenario import Scenario, load_scenario
from sag_app.sim.object_params import FLOOR

SWEEP = Path(__file__).resolve().parents[1] / "benchmarks" / "sweeps" / "room_workspace.toml"
DRAWS = 200


@pytest.fixture(scope="module")
def planned() -> list[tuple[PlannedRun, Scenario]]:
    sweep = load_sweep(SWEEP)
    plan = plan_runs(DRAWS, sweep.seed0, sweep.samplers, sweep.overrides)
    return [(run, load_scenario(sweep.scenario, run.overrides)) for run in plan]  # validates


def test_the_same_seed0_plans_the_same_rooms() -> None:
    sweep = load_sweep(SWEEP)
    one, two = (plan_runs(20, 7, sweep.samplers, sweep.overrides) for _ in range(2))
    assert [r.overrides for r in one] == [r.overrides for r in two]
    other = plan_runs(20, 8, sweep.samplers, sweep.overrides)
    assert [r.overrides for r in one] != [r.overrides for r in other]


def test_every_planned_room_is_a_world_with_one_target(
    planned: list[tuple[PlannedRun, Scenario]],
) -> None:
    for run, scenario in planned:
        world = scenario.world
        assert not world.stool.enabled and not world.bottle.enabled
        targets = [o for o in world.objects if o.matches(scenario.target)]
        assert [o.name for o in targets] == ["target"], run.index
        assert world.robot_yaw == pytest.approx(run.values["room:heading"], abs=1e-6)


def test_the_counts_and_heights_lie_in_their_ranges(
    planned: list[tuple[PlannedRun, Scenario]],
) -> None:
    values = [run.values for run, _ in planned]
    obstacles = {v["room:obstacles"] for v in values}
    distractors = {v["room:distractors"] for v in values}
    assert obstacles <= {0.0, 1.0, 2.0, 3.0, 4.0} and {0.0, 4.0} <= obstacles
    assert distractors <= {0.0, 1.0, 2.0, 3.0} and {0.0, 3.0} <= distractors
    heights = [float(v["room:support_height"]) for v in values]
    assert all(h == 0.0 or 0.05 <= h <= 1.2 for h in heights)
    assert 0.1 < sum(h == 0.0 for h in heights) / DRAWS < 0.3  # the floor: a fifth
    assert min(h for h in heights if h > 0.0) < 0.15 and max(heights) > 1.1
    assert {v["room:kind"] for v in values} == {0.0, 1.0, 2.0, 3.0}
    assert all(1.2 <= v["room:radius"] <= 4.0 for v in values)
    for run, scenario in planned:  # the values count what the world holds
        world = scenario.world
        on_table = run.values["room:support_height"] > 0.0
        assert len(world.obstacles) == run.values["room:obstacles"] + on_table
        assert len(world.objects) == run.values["room:distractors"] + 1


def test_a_third_of_the_rooms_hold_a_distractor_of_the_targets_colour(
    planned: list[tuple[PlannedRun, Scenario]],
) -> None:
    same = 0
    for run, scenario in planned:
        colour = scenario.target.colour
        decoys = [o for o in scenario.world.objects[1:] if o.colour is colour]
        assert all(o.kind is not scenario.target.kind for o in decoys)
        assert run.values["room:same_colour"] == float(bool(decoys))
        same += bool(decoys)
    assert 0.25 < same / DRAWS < 0.42


def test_obstacles_stand_between_the_robot_and_the_target(
    planned: list[tuple[PlannedRun, Scenario]],
) -> None:
    for run, scenario in planned:
        world = scenario.world
        target = world.objects[0]
        r, b = run.values["room:radius"], run.values["room:bearing"]
        assert math.dist(target.pos, (0.0, 0.0)) == pytest.approx(r, abs=0.51)
        ux, uy = math.cos(b), math.sin(b)
        for obstacle in world.obstacles:
            if obstacle.name == "table":
                assert target.support == "table"
                continue
            x, y = obstacle.pos or (0.0, 0.0)
            assert 0.0 < x * ux + y * uy < r, run.index
            assert abs(-x * uy + y * ux) <= LATERAL_M + 1e-6, run.index
        for obj in world.objects[1:]:
            assert obj.support in (FLOOR, target.support)


def test_a_bad_room_table_names_the_file_the_line_and_the_key(tmp_path: Path) -> None:
    path = tmp_path / "sweep.toml"
    path.write_text('scenario = "room_clutter"\n\n[room]\nkinds = ["bottle", "vase"]\n')
    with pytest.raises(ConfigError, match=r"sweep.toml:3: room: .*kinds.*'vase'"):
        load_sweep(path)
    path.write_text('scenario = "room_clutter"\n[room]\nobstacles = [3, 1]\n')
    with pytest.raises(ConfigError, match="obstacles LO must not exceed HI"):
        load_sweep(path)
    path.write_text('scenario = "room_clutter"\n[room]\nwalls = 2\n')
    with pytest.raises(ConfigError, match=r"unknown room key\(s\) \['walls'\]"):
        load_sweep(path)
