"""Graspable objects of a scenario's world and the task's target: parsed and checked, built
into MuJoCo with their kind's shape, mass and colour, resting on their supports; the target
picks the detector's colour range and size cue."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from sag_app.app import RunOptions, assemble
from sag_app.config import build, to_dict
from sag_app.errors import ConfigError
from sag_app.scenario import Scenario, load_scenario
from sag_app.sim.object_params import (
    NOMINAL_SIZE_M,
    Colour,
    ObjectKind,
    TargetParams,
    detector_config,
)
from sag_app.sim.objects import BOTTLE_BODY, target_body
from sag_app.sim.world import build_world
from sag_app.vision.detector import DetectorConfig

ROOM = """
target = { kind = "mug", colour = "red" }

[world.stool]
pos = [2.0, -1.0]
height = 0.5

[world.bottle]
on_stool = true

[[world.obstacles]]
name = "table"
kind = "box"
pos = [2.5, 1.0]
size = [0.6, 0.8, 0.7]

[[world.objects]]
name = "cup"
kind = "mug"
colour = "red"
pos = [2.4, 1.0]
support = "table"
yaw = 1.5708

[[world.objects]]
name = "carton"
kind = "box"
size = [0.05, 0.07, 0.2]
pos = [2.6, 1.2]
support = "table"

[[world.objects]]
name = "soda"
kind = "can"
colour = "green"
pos = [1.8, 1.6]
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def _forward(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return data


def test_objects_parse_with_their_kinds_defaults(tmp_path: Path) -> None:
    scenario = load_scenario(str(_write(tmp_path, ROOM)))
    assert build(Scenario, to_dict(scenario), "round-trip") == scenario
    cup, carton, soda = scenario.world.objects
    assert scenario.target == TargetParams(ObjectKind.MUG, Colour.RED)
    assert cup.size == (0.075, 0.095) and cup.mass == 0.30 and cup.support == "table"
    assert carton.size == (0.05, 0.07, 0.2) and carton.colour is Colour.BLUE
    assert carton.grasp_width_m == 0.05  # a box's narrower side
    assert soda.size == (0.066, 0.122) and soda.mass == 0.37 and soda.support == "floor"
    assert target_body(scenario.world, scenario.target) == "cup"
    assert target_body(load_scenario("sag_bottle").world, TargetParams()) == BOTTLE_BODY


def test_each_object_is_built_on_its_support_with_its_shape_and_mass(tmp_path: Path) -> None:
    world = load_scenario(str(_write(tmp_path, ROOM))).world
    model = build_world(world, 0.001)
    data = _forward(model)
    for name, mass in (("cup", 0.30), ("carton", 0.25), ("soda", 0.37)):
        body = model.body(name)
        assert model.jnt_type[body.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
        assert body.mass[0] == pytest.approx(mass)
    np.testing.assert_allclose(data.body("cup").xpos[2], 0.7, atol=1e-3)  # the table's top
    np.testing.assert_allclose(data.body("soda").xpos, [1.8, 1.6, 0.0], atol=1e-3)
    np.testing.assert_allclose(model.geom("soda_body").size[:2], [0.033, 0.061])
    np.testing.assert_allclose(model.geom("carton_body").size, [0.025, 0.035, 0.1])
    np.testing.assert_allclose(model.geom("cup_body").rgba[:3], Colour.RED.rgb)
    handle = data.geom("cup_handle").xpos - data.body("cup").xpos  # on +x turned by yaw (+y)
    np.testing.assert_allclose(handle, [0.0, 0.0375 + 0.015, 0.0475], atol=1e-4)


def test_objects_come_after_the_obstacles_and_rest_on_their_supports(tmp_path: Path) -> None:
    scenario = load_scenario(str(_write(tmp_path, ROOM)), ["camera.enabled=false"])
    run = assemble(scenario, RunOptions(tmp_path, record=False))
    model, data = run.sim.model, run.sim.data
    names = [model.body(i).name for i in range(model.nbody)]
    assert names[-4:] == ["table", "cup", "carton", "soda"]
    start = {n: data.body(n).xpos.copy() for n in ("cup", "carton", "soda")}
    for _ in range(500):
        run.sim.step()
    for name, xpos in start.items():
        np.testing.assert_allclose(data.body(name).xpos, xpos, atol=2e-3)  # still, upright
        assert abs(data.body(name).xmat[8] - 1.0) < 1e-4


def test_the_target_picks_the_detectors_colour_and_size_cue() -> None:
    assert detector_config(TargetParams()) == DetectorConfig()  # the blue bottle: as before
    can = detector_config(TargetParams(ObjectKind.CAN, Colour.GREEN))
    assert can.target_size_m == NOMINAL_SIZE_M[ObjectKind.CAN] == (0.066, 0.122)
    assert (can.hsv_low, can.hsv_high) == Colour.GREEN.hsv_range()
    assert NOMINAL_SIZE_M[ObjectKind.MUG] == pytest.approx((0.105, 0.095))  # with its handle


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('target={kind="can", colour="blue"}', r"no object in the world is a blue can; it has"),
        (
            'world.objects=[{name="b2", kind="bottle", pos=[3, 2]}]',
            r"2 objects are a blue bottle \(bottle, b2\); keep one",
        ),
        (
            'world.objects=[{name="c", kind="can", pos=[3, 2], support="shelf"}]',
            r"objects\[0\] 'c': support 'shelf' is not one of \['floor', 'stool'\]",
        ),
        (
            'world.objects=[{name="c", kind="can", pos=[-1.7, 1.2], support="stool"}]',
            r"objects\[0\] 'c' at \[-1.7, 1.2\] is not within the top of its support 'stool'",
        ),
        (
            'world.objects=[{name="c", kind="can", pos=[-2.0, 1.25], support="stool"}]',
            r"objects\[0\] 'c' overlaps world.bottle; objects stand apart",
        ),
        (
            'world.objects=[{name="c", kind="can", pos=[0.5, 0.0]}]',
            r"objects\[0\] 'c' on the floor overlaps the robot's start",
        ),
        ('world.objects=[{name="c", kind="box", size=[0.1, 0.1]}]', r"a box's size is 3 numbers"),
        ('world.objects=[{name="c", kind="cone"}]', r"'cone' is not one of \['bottle', 'can'"),
        ('world.objects=[{name="c", colour="pink"}]', r"'pink' is not one of \['blue', 'red'"),
        ('world.objects=[{name="stool_seat", kind="can", pos=[3, 2]}]', r"collides with the model"),
        ('world.objects=[{kind="can", pos=[3, 2]}]', r"an object needs a name"),
    ],
)
def test_bad_objects_and_targets_are_refused_with_what_is_valid(change: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_scenario("sag_bottle", [change])


def test_an_object_on_an_obstacle_or_too_wide_a_target_is_refused(tmp_path: Path) -> None:
    on_table = ROOM.replace("pos = [1.8, 1.6]\n", "pos = [2.5, 0.6]\n")
    with pytest.raises(ConfigError, match=r"'soda' on the floor overlaps obstacle 'table'"):
        load_scenario(str(_write(tmp_path, on_table)))
    wide = ROOM.replace(
        'kind = "mug"\ncolour = "red"', 'kind = "mug"\ncolour = "red"\nsize = [0.09, 0.1]'
    )
    with pytest.raises(ConfigError, match=r"'cup' is 0.09 m wide; the gripper closes on at most"):
        load_scenario(str(_write(tmp_path, wide)))
    named = ROOM + '\n[[world.people]]\nname = "soda"\npos = [-2.0, -2.0]\n'
    with pytest.raises(ConfigError, match=r"objects\[2\] 'soda': its name collides with 'soda'"):
        load_scenario(str(_write(tmp_path, named)))
