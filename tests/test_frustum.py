"""View-frustum culling hides geoms without changing the image: at random robot postures in the
thrown-bottle world (people, a bottle in a hand), the eye-in-hand frame rendered with culling
equals the one rendered without, bit for bit, colour and depth."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Iterator  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sag_app.app import initial_data  # noqa: E402
from sag_app.robot import names  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402
from sag_app.vision.frustum import FrustumCuller  # noqa: E402
from sag_app.vision.renderer import EyeInHandRenderer  # noqa: E402


class _NoCulling(FrustumCuller):
    def cull(self, scene: mujoco.MjvScene, data: mujoco.MjData, aspect: float) -> int:
        return 0


@pytest.fixture(scope="module")
def world() -> Iterator[tuple[mujoco.MjModel, mujoco.MjData, EyeInHandRenderer]]:
    scenario = load_scenario("thrown_bottle")
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    with EyeInHandRenderer(model, names.CAMERA, 320, 240) as renderer:
        yield model, data, renderer


def test_culled_frames_equal_unculled_frames(
    world: tuple[mujoco.MjModel, mujoco.MjData, EyeInHandRenderer],
) -> None:
    model, data, renderer = world
    plain = EyeInHandRenderer(model, names.CAMERA, 320, 240)
    plain._culler = _NoCulling(model)
    robot = load_robot(model)
    arm = np.asarray(robot.index.arm_q)
    rng = np.random.default_rng(3)
    home = data.qpos.copy()
    hidden = []
    try:
        for _ in range(12):
            data.qpos[:] = home
            data.qpos[arm] += rng.uniform(-1.5, 1.5, arm.size)  # the camera looks all around
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            a, b = renderer.render(data), plain.render(data)
            np.testing.assert_array_equal(a.rgb, b.rgb)
            np.testing.assert_array_equal(a.depth, b.depth)
            hidden.append(renderer._culler.cull(renderer._scene, data, 320 / 240))
    finally:
        plain.close()
    assert max(hidden) > 10  # culling did hide geoms (most of the robot, most of the time)
