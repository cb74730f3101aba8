"""The mission under faults: a stuck finger is a missed grasp; a blind camera is object loss; a
leg motor that falls short while walking is a safe stop (the arm folded, the mission failed)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from suite_runs import vision_overrides

from sag_app.app import RunOptions, run_scenario
from sag_app.cli import main
from sag_app.control.references import BaseReference, GaitMode
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.robot.frames import world_to_h, yaw_of_quat_xyzw
from sag_app.scenario import load_scenario
from sag_app.sim.loop import Handler, Simulation
from sag_app.tasks.base import TaskContext, TaskParts

pytestmark = pytest.mark.slow  # whole sag_bottle runs: deselect with -m 'not slow'


def _run(tmp_path: Path, duration: float, fault: str) -> dict[str, Any]:
    out = tmp_path / "run"
    code = main(["run", "sag_bottle", "--duration", str(duration), "--no-record", "--out",
                 str(out), "--set", f"faults=[{fault}]"])  # fmt: skip
    assert code == 0
    metrics: dict[str, Any] = json.loads((out / "metrics.json").read_text())
    return metrics


def test_a_finger_stuck_open_during_the_grasp_is_never_held(tmp_path: Path) -> None:
    """The left finger stuck open from 30 s (the Grasp opens the hand at 23.3 s, closes at
    ~39 s): its pad is pushed in by the bottle, its motor pulls open; never held, no SUCCESS."""
    stuck = '{kind="finger_stuck", joint="finger_left", t_start_s=30.0, duration_s=60.0}'
    metrics = _run(tmp_path, 48.0, stuck)
    assert metrics["faults"][0]["first_acted_s"] == 30.0
    assert "Grasp" in [p["name"] for p in metrics["phases"]]  # it did try
    assert all(e["event"] != "held" for e in metrics["grasp_events"])
    assert metrics["success"] is not True and metrics["tree_status"] != "SUCCESS"


def test_a_camera_blind_for_2_s_in_the_approach_loses_the_bottle_and_finds_it(
    tmp_path: Path,
) -> None:
    """Measured: Approach → Search at 15.06 s (1.06 s into the blackout), back to Approach at
    16.02 s (the first frames after it), held at 51.5 s (unfaulted: 40.8 s)."""
    blind = '{kind="camera_blackout", t_start_s=14.0, duration_s=2.0}'
    metrics = _run(tmp_path, 90.0, blind)
    phases = [(p["name"], p["t_start"]) for p in metrics["phases"]]
    assert phases[1][0] == "Approach" and phases[1][1] < 14.0  # the Approach was under way
    lost = [t for name, t in phases if name == "Search" and 14.0 < t < 16.0]
    assert lost, phases  # the object counts as lost during the blackout...
    again = [t for name, t in phases if name == "Approach" and t > lost[0]]
    assert again and again[0] < 17.0  # ...and is seen again within 1 s of the frames' return
    assert metrics["success"] is True and metrics["fell"] is False


class SafeStopWatch(Handler):
    """From the truth and the references: what the tree asked of the base when the torque
    monitor latched, whether the gripper's reference changed after it, and the true wrist
    point in the Horizontal Frame at the end, against the Search's home reference."""

    def __init__(self, ctx: TaskContext, parts: TaskParts) -> None:
        self.robot, self.refs = ctx.robot, ctx.refs
        self.monitor = parts.controller.legs.monitor  # type: ignore[attr-defined]
        mission = MissionContext(ctx.scenario.mission, ArmGeometry.of(ctx.robot))
        self.home_h = mission.circle.point(0.0)
        self.base_at_latch: BaseReference | None = None
        self.gripper_at_latch: float | None = None
        self.gripper_changed = False
        self.wr_h_end = np.full(3, np.nan)
        self.base_z_end, self.base_speed_end = np.nan, np.nan

    def after_step(self, sim: Simulation) -> None:
        if self.monitor.tripped is None:
            return
        opening = self.refs.gripper.opening
        if self.base_at_latch is None:
            self.base_at_latch = dataclasses.replace(self.refs.base)
            self.gripper_at_latch = opening
        self.gripper_changed |= opening != self.gripper_at_latch

    def close(self, sim: Simulation) -> None:
        data, truth = self.robot.pin.createData(), sim.truth
        pin.framesForwardKinematics(self.robot.pin, data, truth.q)
        p_w = data.oMf[self.robot.index.frame_wr].translation
        self.wr_h_end = world_to_h(p_w, truth.base_pos, yaw_of_quat_xyzw(truth.base_quat_xyzw))
        self.base_z_end = float(truth.base_pos[2])
        self.base_speed_end = float(np.linalg.norm(truth.v[0:3]))


#: a half-derated front-left knee from 18 s: the Approach walks towards the bottle at 0.3 m/s
#: (from 16.8 s, the heading aligned; measured without the fault)
KNEE_DERATE = '{kind="torque_derate", joint="FL_KFE", fraction=0.5, t_start_s=18.0}'
#: the tree ends at most this long after the latch: fold_time_limit (6 s) and a tick
SAFE_STOP_BOUND_S = 6.04


def test_a_leg_motor_falling_short_while_walking_folds_the_arm_and_fails_the_mission(
    tmp_path: Path,
) -> None:
    """The monitor latches, the tree's guard halts the walk, the arm folds to the home
    reference with the gripper untouched, the legs hold their lowered stand and the root fails:
    ``motor_fault``. Measured: latched at 18.06 s (60 ms after the onset), SafeStop from the
    next tree tick (18.08 s), the tree failed at 19.06 s (1.00 s after the latch); the true
    wrist point 1.8 cm from its home reference at the end, the base at 0.447 m (the stand 5 cm
    lower), at least 0.407 m."""
    watches: list[SafeStopWatch] = []

    def watch(ctx: TaskContext, parts: TaskParts) -> Handler:
        watches.append(SafeStopWatch(ctx, parts))
        return watches[-1]

    overrides = ["sim.duration_s=25", f"faults=[{KNEE_DERATE}]", *vision_overrides()]
    scenario = load_scenario("sag_bottle", overrides)
    m = run_scenario(scenario, RunOptions(tmp_path, record=False, extra_handlers=(watch,)))
    (w,) = watches
    stopped = m["gait_stopped"]
    assert stopped is not None and stopped["joint"] == "FL_KFE", stopped
    assert 18.0 < stopped["t_s"] < 18.3, stopped
    assert w.base_at_latch is not None and w.base_at_latch.gait is GaitMode.TROT
    assert w.base_at_latch.v_forward > 0.0  # walking when the motor fell short
    assert m["fell"] is False and m["min_base_height_m"] > 0.3
    assert m["success"] is False and m["failure"] == "motor_fault"
    assert m["tree_status"] == "FAILURE"
    last = m["phases"][-1]
    assert last["name"] == "SafeStop" and m["phases"][-2]["name"] == "Approach", m["phases"]
    latency = last["t_end"] - stopped["t_s"]
    assert last["t_start"] - stopped["t_s"] <= 0.021  # noticed at the next tree tick
    assert 0.0 < latency <= SAFE_STOP_BOUND_S, latency
    assert latency < 3.0, latency  # the fold settled (its time limit did not end it)
    assert not w.gripper_changed  # the gripper kept its reference
    err = float(np.linalg.norm(w.wr_h_end - w.home_h))
    assert err < 0.05, (w.wr_h_end.tolist(), w.home_h.tolist())
    lowered = w.base_at_latch.height - scenario.locomotion.monitor.lower_m
    assert abs(w.base_z_end - lowered) < 0.02 and w.base_speed_end < 0.02  # the lowered stand
