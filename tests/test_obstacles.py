"""Obstacles of a scenario's world: parsed and checked, built into MuJoCo with the right shape
and pose, static or resting free on the floor."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from sag_app.app import RunOptions, assemble
from sag_app.config import build, to_dict
from sag_app.errors import ConfigError
from sag_app.robot.model import load_robot
from sag_app.scenario import Scenario, load_scenario
from sag_app.sim.obstacle_params import DEFAULT_COLOUR, ObstacleKind
from sag_app.sim.world import build_world
from sag_app.tasks.interaction import BodyCollisions

COURSE = """
[[world.obstacles]]
name = "crate"
kind = "box"
pos = [2.0, 1.0]
size = [0.6, 0.4, 0.5]
yaw = 0.3

[[world.obstacles]]
name = "drum"
kind = "cylinder"
pos = [-2.0, 1.5]
radius = 0.3
height = 0.8
colour = [0.6, 0.3, 0.1]

[[world.obstacles]]
name = "back_wall"
kind = "wall"
start = [-1.5, -1.0]
end = [-1.5, 1.0]
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def _obstacles(*tables: str) -> str:
    return "world.obstacles=[" + ", ".join(tables) + "]"


def _forward(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return data


def _yaw_of(data: mujoco.MjData, geom: str) -> float:
    xmat = data.geom(geom).xmat.reshape(3, 3)
    np.testing.assert_allclose(xmat[:, 2], [0.0, 0.0, 1.0], atol=1e-9)  # upright
    return math.atan2(xmat[1, 0], xmat[0, 0])


def test_obstacles_parse_with_their_kinds_defaults(tmp_path: Path) -> None:
    scenario = load_scenario(str(_write(tmp_path, COURSE)))
    assert build(Scenario, to_dict(scenario), "round-trip") == scenario  # as replay.json has it
    world = scenario.world
    crate, drum, wall = world.obstacles
    assert crate.kind is ObstacleKind.BOX and crate.size == (0.6, 0.4, 0.5) and crate.yaw == 0.3
    assert crate.colour == DEFAULT_COLOUR and crate.mass is None and crate.height is None
    assert drum.kind is ObstacleKind.CYLINDER and drum.colour == (0.6, 0.3, 0.1)
    assert (wall.height, wall.thickness) == (1.0, 0.1)  # a wall's defaults
    box = load_scenario("settle", [_obstacles("{name='b', pos=[2, 0], size=[1, 1, 1]}")])
    assert box.world.obstacles[0].kind is ObstacleKind.BOX and box.world.obstacles[0].yaw == 0.0


def test_each_kind_is_built_with_its_size_and_pose(tmp_path: Path) -> None:
    model = build_world(load_scenario(str(_write(tmp_path, COURSE))).world, 0.001)
    data = _forward(model)
    crate, drum, wall = (model.geom(n) for n in ("crate", "drum", "back_wall"))
    assert crate.type == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(crate.size, [0.3, 0.2, 0.25])
    np.testing.assert_allclose(data.geom("crate").xpos, [2.0, 1.0, 0.25])
    assert _yaw_of(data, "crate") == pytest.approx(0.3)
    assert drum.type == mujoco.mjtGeom.mjGEOM_CYLINDER
    np.testing.assert_allclose(drum.size[:2], [0.3, 0.4])
    np.testing.assert_allclose(data.geom("drum").xpos, [-2.0, 1.5, 0.4])
    np.testing.assert_allclose(drum.rgba, [0.6, 0.3, 0.1, 1.0])
    assert wall.type == mujoco.mjtGeom.mjGEOM_BOX  # 2 m along y, 0.1 m thick, 1 m high
    np.testing.assert_allclose(wall.size, [1.0, 0.05, 0.5])
    np.testing.assert_allclose(data.geom("back_wall").xpos, [-1.5, 0.0, 0.5])
    assert _yaw_of(data, "back_wall") == pytest.approx(math.pi / 2)
    things = BodyCollisions(model, load_robot(model), model.body("bottle").id)._things
    for name in ("crate", "drum", "back_wall"):  # static: welded to the world, no joint
        body = model.body(name)
        assert body.jntnum[0] == 0 and model.body_weldid[body.id] == 0
        assert model.geom(name).id in things  # the robot touching it is a collision


def test_obstacles_come_after_the_props() -> None:
    """The props' bodies keep their ids; the default world has no obstacle at all."""
    plain = load_scenario("sag_bottle")
    course = load_scenario("obstacle_course")
    assert plain.world.obstacles == ()
    before, after = build_world(plain.world, 0.001), build_world(course.world, 0.001)
    names = [after.body(i).name for i in range(after.nbody)]
    assert names[: before.nbody] == [before.body(i).name for i in range(before.nbody)]
    assert names[before.nbody :] == ["crate", "back_wall"]


def test_a_free_obstacle_rests_on_the_floor(tmp_path: Path) -> None:
    drum = "{name='drum', kind='cylinder', pos=[0.0, 1.5], radius=0.2, height=0.6, mass=8.0}"
    crate = "{name='crate', kind='box', pos=[2.0, 1.0], size=[0.5, 0.4, 0.3], yaw=0.4, mass=5.0}"
    scenario = load_scenario("settle", [_obstacles(drum, crate), "camera.enabled=false"])
    run = assemble(scenario, RunOptions(tmp_path, record=False))
    model, data = run.sim.model, run.sim.data
    for name, mass in (("drum", 8.0), ("crate", 5.0)):
        joint = model.joint(name)
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_FREE
        assert model.body(name).mass[0] == pytest.approx(mass)
    for _ in range(500):
        run.sim.step()
    np.testing.assert_allclose(data.body("drum").xpos, [0.0, 1.5, 0.0], atol=2e-3)
    np.testing.assert_allclose(data.body("crate").xpos, [2.0, 1.0, 0.0], atol=2e-3)
    assert _yaw_of(data, "crate") == pytest.approx(0.4, abs=1e-3)
    for name in ("drum", "crate"):
        assert np.linalg.norm(data.joint(name).qvel) < 0.01  # at rest
        assert abs(data.geom(name).xmat[8] - 1.0) < 1e-4  # upright


def test_an_obstacle_on_the_robots_start_is_refused(tmp_path: Path) -> None:
    text = COURSE.replace("pos = [2.0, 1.0]", "pos = [0.9, 0.0]")
    with pytest.raises(
        ConfigError, match=r"bad\.toml: key 'world': obstacles\[0\] 'crate' .* overlaps the robot's"
    ):
        load_scenario(str(_write(tmp_path, text)))
    beside = _obstacles("{name='crate', pos=[0.0, 0.75], size=[0.3, 0.3, 0.5]}")
    assert load_scenario("settle", [beside]).world.obstacles  # clear of a robot facing +x
    with pytest.raises(ConfigError, match=r"'crate' .* overlaps the robot's start"):
        load_scenario("settle", [beside, "world.robot_yaw=1.5708"])  # turned: its length is y


def test_an_obstacle_on_a_stool_or_a_person_is_refused() -> None:
    crate = _obstacles("{name='crate', pos=[1.5, 0.0], size=[0.3, 0.3, 0.5]}")
    with pytest.raises(ConfigError, match=r"'crate' .* overlaps world\.stool \(radius 0\.2 m"):
        load_scenario("settle", [crate])  # the stool at (1.2, 0)
    assert load_scenario("settle", [crate, "world.stool.enabled=false"]).world.obstacles
    second = "world.second_stool={enabled=true, pos=[-2.0, 0.0]}"
    drum = _obstacles("{name='drum', kind='cylinder', pos=[-2.3, 0.0], radius=0.2, height=0.5}")
    with pytest.raises(ConfigError, match=r"'drum' .* overlaps world\.second_stool"):
        load_scenario("settle", [second, drum])
    alice = "world.people=[{name='alice', pos=[2.0, 1.5]}]"
    wall = _obstacles("{name='w', kind='wall', start=[1.0, 1.5], end=[3.0, 1.5]}")
    with pytest.raises(ConfigError, match=r"'w' .* overlaps person 'alice'"):
        load_scenario("settle", [alice, wall])


def test_names_are_unique_among_obstacles_and_people() -> None:
    a = "{name='crate', pos=[2.0, 2.0], size=[0.3, 0.3, 0.5]}"
    b = "{name='crate', pos=[-2.0, 2.0], size=[0.3, 0.3, 0.5]}"
    with pytest.raises(
        ConfigError, match=r"key 'world': obstacles: the name 'crate' is used twice"
    ):
        load_scenario("settle", [_obstacles(a, b)])
    alice = "world.people=[{name='alice', pos=[3.0, -1.5]}]"
    hand = _obstacles("{name='alice_hand', pos=[-2.0, 2.0], size=[0.3, 0.3, 0.5]}")
    with pytest.raises(ConfigError, match=r"names 'alice_hand' and 'alice' collide"):
        load_scenario("settle", [alice, hand])
    trunk = _obstacles("{name='trunk', pos=[2.0, 2.0], size=[0.3, 0.3, 0.5]}")
    with pytest.raises(ConfigError, match=r"obstacles\[0\]': name 'trunk' collides with the model"):
        load_scenario("settle", [trunk])
    with pytest.raises(ConfigError, match="an obstacle needs a name"):
        load_scenario("settle", [_obstacles("{pos=[2.0, 2.0], size=[0.3, 0.3, 0.5]}")])


def test_a_bad_kind_lists_the_valid_kinds(tmp_path: Path) -> None:
    text = COURSE.replace('kind = "wall"', 'kind = "pyramid"')
    with pytest.raises(
        ConfigError,
        match=r"bad\.toml: key 'world\.obstacles\[2\]\.kind': "
        r"'pyramid' is not one of \['box', 'cylinder', 'wall'\]",
    ):
        load_scenario(str(_write(tmp_path, text)))


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("{name='c', pos=[2.0, 2.0]}", r"a box needs size \(a box has pos, size, yaw\)"),
        ("{name='c', kind='cylinder', pos=[2.0, 2.0], radius=0.2}", r"a cylinder needs height"),
        ("{name='c', pos=[2, 2], size=[1, 1, 1], radius=0.2}", r"radius is not a box key"),
        ("{name='c', kind='wall', start=[2, 2], end=[2, 2]}", r"0\.000 m apart"),
        ("{name='c', pos=[2, 2], size=[1, 0, 1]}", r"size': value 0\.0 out of range \[0\.01"),
        ("{name='c', kind='cylinder', pos=[2, 2], radius=0.2, height=9}", r"height': value 9"),
        ("{name='c', kind='cylinder', pos=[2, 2], radius=nan, height=1}", r"radius': .*finite"),
        ("{name='slip_patch0', pos=[2, 2], size=[1, 1, 1]}", r"a slip patch's geom"),
        ("{name='a-b', pos=[2, 2], size=[1, 1, 1]}", r"an obstacle's name is a letter"),
    ],
)
def test_shape_keys_are_checked_per_kind(table: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_scenario("settle", [_obstacles(table)])


def test_the_obstacle_course_builds() -> None:
    scenario = load_scenario("obstacle_course")
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = _forward(model)
    np.testing.assert_allclose(data.geom("crate").xpos, [1.7, 0.0, 0.25])
    np.testing.assert_allclose(model.geom("back_wall").size, [0.75, 0.05, 0.5])
    np.testing.assert_allclose(data.body("bottle").xpos[:2], [3.2, 0.0])


def test_the_hand_on_a_distractor_is_a_wrong_object_anything_else_a_collision(
    tmp_path: Path,
) -> None:
    """:meth:`BodyCollisions.touched` from the contact pairs it noted: the gripper on a
    distractor object names the distractor; the gripper on an obstacle (a table the target
    stands on is one) or any other body on anything names an obstacle."""
    model = build_world(load_scenario(str(_write(tmp_path, COURSE))).world, 0.001)
    watch = BodyCollisions(model, load_robot(model), model.body("bottle").id)
    gripper, trunk = model.body("gripper").id, model.body("trunk").id
    crate, drum = model.body("crate").id, model.body("drum").id
    assert watch.touched(["crate"], ["drum"]) is None
    watch.pairs = {(gripper, crate): 1.0}
    assert watch.touched(["crate"], ["drum"]) == "obstacle"
    watch.pairs = {(trunk, drum): 1.0}
    assert watch.touched(["crate"], ["drum"]) == "obstacle"
    watch.pairs = {(trunk, crate): 1.0, (gripper, drum): 2.0}
    assert watch.touched(["crate"], ["drum"]) == "distractor"
