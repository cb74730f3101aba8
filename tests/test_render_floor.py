"""The renderer draws the infinite floor as a finite plane of the same extent with a coarse grid
(``sag_app.vision.renderer.finite_planes``): the sim's model is untouched, and the image within
20 m is the one MuJoCo's infinite plane gives, to one colour level and a relative 2e-5 of
depth (the floor's triangles differ, so its float32 depth rounds differently)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sag_app.app import initial_data  # noqa: E402
from sag_app.robot import names  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402
from sag_app.vision import renderer as renderer_module  # noqa: E402
from sag_app.vision.renderer import EyeInHandRenderer, finite_planes  # noqa: E402


def test_only_the_renderers_copy_of_the_floor_is_finite() -> None:
    scenario = load_scenario("sag_bottle")
    model = build_world(scenario.world, scenario.sim.timestep_s)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    before = model.geom_size[floor].copy()
    drawn = finite_planes(model)
    np.testing.assert_array_equal(model.geom_size[floor], before)  # the sim's model
    assert drawn is not model and drawn.geom_size[floor, 0] == drawn.geom_size[floor, 1]
    zfar = model.vis.map.zfar * model.stat.extent  # MuJoCo's infinite plane: ±(2.1 zfar + 4) / 2
    assert (2.1 * zfar + 4.0) / 2 <= drawn.geom_size[floor, 0] < (2.1 * zfar + 4.0) / 2 + 1.0


def test_the_finite_floor_looks_like_the_infinite_one(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    scenario = load_scenario("sag_bottle")
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    finite = EyeInHandRenderer(model, names.CAMERA, 320, 240)
    monkeypatch.setattr(renderer_module, "finite_planes", lambda m: m)
    infinite = EyeInHandRenderer(model, names.CAMERA, 320, 240)
    arm = np.asarray(load_robot(model).index.arm_q)
    home = data.qpos.copy()
    rng = np.random.default_rng(5)
    try:
        for _ in range(8):
            data.qpos[:] = home
            data.qpos[arm] += rng.uniform(-1.2, 1.2, arm.size)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            a, b = finite.render(data), infinite.render(data)
            near = (a.depth < 20.0) & (b.depth < 20.0)
            np.testing.assert_allclose(a.depth[near], b.depth[near], rtol=2e-5)
            diff = np.abs(a.rgb.astype(int) - b.rgb.astype(int))[near]
            assert diff.max(initial=0) <= 1
    finally:
        finite.close()
        infinite.close()
