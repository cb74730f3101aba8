"""The grasp check's camera cue on rendered images: a bottle between the pads is seen whole in
a small world and in a wide one (people 6 m away), since the camera's clipping planes do not
scale with the world's size (``sag_app.sim.world.CAMERA_NEAR_M``); the same bottle left
0.3 m ahead of the pads is located there, and the cue disagrees."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sag_app.app import initial_data  # noqa: E402
from sag_app.mission.held import camera_agrees  # noqa: E402
from sag_app.mission.params import MissionParams  # noqa: E402
from sag_app.robot import names  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.world import CAMERA_FAR_M, CAMERA_NEAR_M, build_world  # noqa: E402
from sag_app.vision.detector import ColourDetector, DetectorConfig  # noqa: E402
from sag_app.vision.renderer import EyeInHandRenderer  # noqa: E402

FAR_PEOPLE = (
    'world.people=[{name="alice", pos=[6.0, 3.0], hand=[5.6, 2.7, 1.05]}, '
    '{name="bob", pos=[6.0, -3.0], hand=[5.6, -2.7, 1.05]}]'
)
WORLDS = {"sag_bottle": ("sag_bottle", ()), "people 6 m away": ("thrown_bottle", (FAR_PEOPLE,))}


def world(key: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    name, overrides = WORLDS[key]
    scenario = load_scenario(name, list(overrides))
    model = build_world(scenario.world, scenario.sim.timestep_s)
    return model, initial_data(model, load_robot(model), scenario)


@pytest.mark.parametrize("key", list(WORLDS))
def test_clipping_planes_do_not_scale_with_the_world(key: str) -> None:
    model, _ = world(key)
    assert model.vis.map.znear * model.stat.extent == pytest.approx(CAMERA_NEAR_M)
    assert model.vis.map.zfar * model.stat.extent == pytest.approx(CAMERA_FAR_M)


@pytest.mark.parametrize("key", list(WORLDS))
def test_a_bottle_between_the_pads_is_seen_in_the_hand(key: str) -> None:
    model, data = world(key)
    if key != "sag_bottle":  # the wide world really is wide: MuJoCo's own near plane > 5 cm
        assert 0.01 * model.stat.extent > 0.05
    gid = mujoco.mj_name2id
    pads = [gid(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("pad_left", "pad_right")]
    between = data.geom_xpos[pads].mean(axis=0)
    flange = data.xmat[gid(model, mujoco.mjtObj.mjOBJ_BODY, "gripper")].reshape(3, 3)
    # the bottle's axis along the flange x axis (image up), its centre between the pads
    axes = np.column_stack([flange[:, 1], flange[:, 2], flange[:, 0]])
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, axes.reshape(-1))
    joint = model.joint("bottle")
    centre = model.site("bottle_centre").pos
    qpos = data.qpos[joint.qposadr[0] : joint.qposadr[0] + 7]
    qpos[:3] = between - axes @ centre
    qpos[3:] = quat
    mujoco.mj_forward(model, data)
    params = MissionParams()
    with EyeInHandRenderer(model, names.CAMERA, 640, 480) as renderer:
        detector = ColourDetector(renderer.intrinsics, DetectorConfig())
        detection = detector.detect(renderer.render(data))
        assert detection.mask is not None
        assert detection.area_px / detection.mask.size > 0.5  # its whole body, not two edges
        assert camera_agrees(detection, detection.t, params)
        qpos[:3] += 0.3 * flange[:, 2]  # left behind: the hand lifted away from it
        mujoco.mj_forward(model, data)
        behind = detector.detect(renderer.render(data))
    assert behind.visible and behind.depth > params.held_max_depth
    assert not camera_agrees(behind, behind.t, params)
