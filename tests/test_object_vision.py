"""What the camera tells of the world's objects, on rendered frames: the target's size cue picks
it over an object of its colour and another kind, whichever of the two is asked for, and the
mask's width times its depth measures the object's width (the gripper's opening), its lower
edge the height of what it stands on (the grasp's floor), and its upper edge less its lower its
height, which with the width tells its kind (the grasp's check)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sag_app.app import initial_data  # noqa: E402
from sag_app.mission.grasp import KIND_MARGIN  # noqa: E402
from sag_app.mission.sensed import GRIPPER_STROKE_M, grasp_opening, measured_width  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.object_params import (  # noqa: E402
    DEFAULT_SIZE_M,
    KIND_SHAPES,
    Colour,
    ObjectKind,
    TargetParams,
    detector_config,
)
from sag_app.sim.world import build_world  # noqa: E402
from sag_app.vision.detector import Detection, DetectorConfig  # noqa: E402
from sag_app.vision.kinds import nearest_kind  # noqa: E402
from sag_app.vision.worker import VisionCore, VisionSetup, WorldSnapshot  # noqa: E402

#: a blue bottle, a blue can and a blue carton on the floor side by side, all in the start's
#: camera frame
WORLD = [
    "world.stool.enabled=false",
    "world.bottle.on_stool=false",
    "world.bottle.pos=[1.7, 0.3, 0.0]",
    "world.objects=[{name='soda', kind='can', pos=[1.7, -0.05]},"
    " {name='carton', kind='box', pos=[1.7, -0.35]}]",
]


BODY = {ObjectKind.BOTTLE: "bottle", ObjectKind.CAN: "soda", ObjectKind.BOX: "carton"}


def _start_detection(
    overrides: list[str], config: DetectorConfig
) -> tuple[Detection, mujoco.MjModel, mujoco.MjData]:
    """The detection of the start's frame of ``sag_bottle`` with ``overrides``, by a detector
    of ``config``; the world's model and its start."""
    scenario = load_scenario("sag_bottle", overrides)
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    snap = WorldSnapshot(
        0, 0.0, data.qpos.copy(), data.mocap_pos.copy(), data.mocap_quat.copy(), False
    )
    core = VisionCore(model, VisionSetup(640, 480, detector=config))
    try:
        return core.process(snap).detection, model, data
    finally:
        core.close()


def _detect(
    target: TargetParams, config: DetectorConfig | None = None
) -> tuple[Detection, np.ndarray]:
    """The start's detection with the target's detector (or ``config``), and where the
    target's body is."""
    kind = target.kind.value
    det, model, data = _start_detection(
        [*WORLD, f"target={{kind='{kind}', colour='blue'}}"], config or detector_config(target)
    )
    return det, data.xpos[model.body(BODY[target.kind]).id].copy()


@pytest.mark.parametrize("kind", [ObjectKind.CAN, ObjectKind.BOX])
def test_the_size_cue_picks_the_target_kind_among_blue_objects(kind: ObjectKind) -> None:
    det, where = _detect(TargetParams(kind))
    assert det.visible
    np.testing.assert_allclose(det.p_w[:2], where[:2], atol=0.06)


def test_the_size_cue_picks_the_bottle_over_a_blue_can_and_box() -> None:
    det, where = _detect(TargetParams())
    assert det.visible
    np.testing.assert_allclose(det.p_w[:2], where[:2], atol=0.06)


def test_the_width_from_the_depth_sets_the_opening() -> None:
    """A can's silhouette is its diameter; a box's lies between its side and its diagonal."""
    can, _ = _detect(TargetParams(ObjectKind.CAN))
    assert measured_width([can]) == pytest.approx(0.066, rel=0.1)
    assert grasp_opening(measured_width([can])) == GRIPPER_STROKE_M  # 0.086 > the stroke
    box, _ = _detect(TargetParams(ObjectKind.BOX))
    width = measured_width([box])
    assert width is not None and 0.06 <= width <= 1.1 * 0.06 * np.sqrt(2.0)
    assert grasp_opening(width) == pytest.approx(min(width + 0.02, GRIPPER_STROKE_M))


@pytest.mark.parametrize("kind", [ObjectKind.BOTTLE, ObjectKind.CAN, ObjectKind.BOX])
def test_the_blobs_lower_edge_is_the_support_top(kind: ObjectKind) -> None:
    """Each object stands on the floor 1.7 m ahead, seen from the start's camera pose: the ray
    through its blob's lower edge at the median depth meets it within 2 cm of the floor."""
    det, _ = _detect(TargetParams(kind))
    assert det.visible and not det.touches_border
    assert det.z_low_w == pytest.approx(0.0, abs=0.02)


@pytest.mark.parametrize("kind", [ObjectKind.BOTTLE, ObjectKind.CAN, ObjectKind.BOX])
def test_the_blobs_edges_measure_its_height_and_the_size_tells_its_kind(kind: ObjectKind) -> None:
    """The blob's upper edge less its lower edge is the object's height (within 10 %), and
    with the measured width the nearest kind the robot knows is the object's own; each other
    kind is farther by more than the grasp's margin."""
    det, _ = _detect(TargetParams(kind))
    assert det.visible and not det.touches_border
    height = det.z_top_w - det.z_low_w
    assert height == pytest.approx(DEFAULT_SIZE_M[kind][-1], rel=0.1)
    width = measured_width([det])
    assert width is not None
    seen = nearest_kind(KIND_SHAPES, width, height)
    assert seen.name == kind.value
    others = [k.distance(width, height) for k in KIND_SHAPES if k is not seen]
    assert min(others) - seen.distance(width, height) > KIND_MARGIN


def test_the_opening_keeps_the_margin_within_the_stroke() -> None:
    assert grasp_opening(None) == GRIPPER_STROKE_M  # not measured: wide open
    assert grasp_opening(0.05) == pytest.approx(0.07)
    assert grasp_opening(0.07) == GRIPPER_STROKE_M  # the bottle: the whole stroke, as before
    assert grasp_opening(float("nan")) == GRIPPER_STROKE_M


@pytest.mark.parametrize("colour", ["red", "green", "yellow"])
def test_each_colours_range_finds_its_object_only(colour: str) -> None:
    """A mug of the colour among the blue objects, the stool and the robot in the frame."""
    mug = f"{{name='cup', kind='mug', colour='{colour}', pos=[1.7, 0.65]}}"
    objects = WORLD[-1].replace("world.objects=[", f"world.objects=[{mug}, ")
    target = TargetParams(ObjectKind.MUG, Colour(colour))
    over = [*WORLD[:-1], objects, f"target={{kind='mug', colour='{colour}'}}"]
    det, model, data = _start_detection(over, detector_config(target))
    assert det.visible
    np.testing.assert_allclose(det.p_w[:2], data.xpos[model.body("cup").id][:2], atol=0.08)


@pytest.mark.parametrize("yaw", [0.0, 0.35, -0.6, 1.2])
def test_a_box_s_faces_are_measured_from_the_depth(yaw: float) -> None:
    """A lone box's faces' yaw, seen from the start: its rows traced across one face or two,
    modulo a quarter turn, within 3 deg of the box's heading."""
    from sag_app.robot.frames import wrap_quarter

    over = [
        "world.stool.enabled=false",
        "world.bottle.enabled=false",
        f"world.objects=[{{name='target', kind='box', pos=[1.7, 0.0], yaw={yaw}}}]",
        "target={kind='box', colour='blue'}",
    ]
    det, _, _ = _start_detection(over, detector_config(TargetParams(ObjectKind.BOX)))
    assert det.visible
    assert abs(wrap_quarter(det.face_yaw_w - yaw)) < np.radians(3.0)
