"""A blue box beside the blue bottle: the size cue picks the bottle on rendered frames, and the
mission grasps the bottle, never the box."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from suite_runs import vision_overrides  # noqa: E402

from sag_app.app import RunOptions, initial_data, run_scenario  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402
from sag_app.vision.detector import DetectorConfig  # noqa: E402
from sag_app.vision.worker import VisionCore, VisionSetup, WorldSnapshot  # noqa: E402


def test_the_size_cue_picks_the_bottle_over_the_larger_blue_box_on_a_rendered_frame() -> None:
    """The start's camera frame holds both blue blobs; by area the box's would win."""
    scenario = load_scenario("blue_decoy")
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    snap = WorldSnapshot(
        0, 0.0, data.qpos.copy(), data.mocap_pos.copy(), data.mocap_quat.copy(), False
    )
    bottle = data.xpos[model.body("bottle").id]
    box = data.xpos[model.body("blue_box").id]
    found = {}
    for name, config in (("size", None), ("area", DetectorConfig(target_size_m=None))):
        core = VisionCore(model, VisionSetup(640, 480, detector=config))
        try:
            found[name] = core.process(snap).detection
        finally:
            core.close()
    assert found["size"].visible and found["area"].visible
    assert np.linalg.norm(found["size"].p_w[:2] - bottle[:2]) < 0.1
    assert np.linalg.norm(found["area"].p_w[:2] - box[:2]) < 0.15
    assert found["area"].area_px > 10 * found["size"].area_px


@pytest.mark.slow
def test_the_mission_grasps_the_bottle_and_never_touches_the_box(tmp_path: Path) -> None:
    scenario = load_scenario("blue_decoy", ["sim.duration_s=45", *vision_overrides()])
    m = run_scenario(scenario, RunOptions(tmp_path, record=False))
    assert m["fell"] is False
    assert m["success"] is True and m["failure"] is None, m["phases"]
    assert m["collided_s"] is None, m["collisions"]  # neither the box nor anything else
    assert m["time_to_grasp_s"] < 60.0  # held at 27.9 s (measured)
