"""Assemble a run from a scenario: world, robot, task, handlers; run it; write its outputs.

Outputs in the run directory (nothing is half-written: files are written whole at the end, the
recording is flushed on every exit path):

* ``metrics.json``: scenario, seed, sim/wall time, RTF, ``fell``, ``success``, ``state_hash`` and
  the task's own metrics;
* ``replay.json``: what is needed to re-simulate (scenario table, seed, overrides, versions);
* ``run.rrd``: the rerun recording (unless disabled).
"""

from __future__ import annotations

import json
import logging
import os
import platform
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import sag_app  # noqa: E402
from sag_app.config import to_dict  # noqa: E402
from sag_app.control.references import References  # noqa: E402
from sag_app.robot.model import RobotModel, load_robot  # noqa: E402
from sag_app.scenario import Scenario, Task  # noqa: E402
from sag_app.sim.blueprint import default_blueprint  # noqa: E402
from sag_app.sim.camera import CameraSensor  # noqa: E402
from sag_app.sim.disturbance import ExternalForces  # noqa: E402
from sag_app.sim.loop import Handler, Simulation  # noqa: E402
from sag_app.sim.monitor import FallMonitor  # noqa: E402
from sag_app.sim.people import People  # noqa: E402
from sag_app.sim.recorder import RerunRecorder, StateHasher, recording_id  # noqa: E402
from sag_app.sim.runner import ProgressFn, RunTiming, SimRunner  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402
from sag_app.tasks import locomotion, mission, servo, settle  # noqa: E402
from sag_app.tasks.base import TaskContext, TaskParts  # noqa: E402

log = logging.getLogger(__name__)

TaskBuilder = Callable[[TaskContext], TaskParts]
#: an extra output of a run (video, live viewer): built once the task exists, run last
ExtraHandler = Callable[[TaskContext, TaskParts], Handler]
TASKS: dict[Task, TaskBuilder] = {
    Task.SETTLE: settle.build,
    Task.LOCOMOTION: locomotion.build,
    Task.MISSION: mission.build,
    Task.SERVO: servo.build,
}


@dataclass(frozen=True)
class RunOptions:
    """How to run a scenario (CLI flags)."""

    out_dir: Path
    record: bool = True
    overrides: tuple[str, ...] = ()
    progress: ProgressFn | None = None
    rerun_viewer: bool = False  # also stream the recording to a spawned rerun viewer
    extra_handlers: tuple[ExtraHandler, ...] = ()


@dataclass
class Run:
    """A run assembled and ready to go."""

    scenario: Scenario
    sim: Simulation
    parts: TaskParts
    hasher: StateHasher
    falls: FallMonitor
    camera: CameraSensor | None
    people: People | None = None


def initial_data(model: mujoco.MjModel, robot: RobotModel, scenario: Scenario) -> mujoco.MjData:
    """MjData at the robot's home pose, yawed and perturbed with the scenario's generator."""
    data = mujoco.MjData(model)
    robot.set_home(data)
    yaw = scenario.world.robot_yaw
    if yaw != 0.0:
        a = robot.index.root_qpos
        turn = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        mujoco.mju_mulQuat(data.qpos[a + 3 : a + 7], turn, data.qpos[a + 3 : a + 7].copy())
    rng = np.random.default_rng(scenario.seed)
    noise = scenario.world.init_joint_noise
    if noise > 0.0:
        adr = robot.index.joint_qpos
        data.qpos[adr] += rng.uniform(-noise, noise, size=len(adr))
    mujoco.mj_forward(model, data)
    return data


def assemble(scenario: Scenario, options: RunOptions) -> Run:
    """Build world, robot, task and handlers for a scenario."""
    model = build_world(scenario.world, scenario.sim.timestep_s)
    robot = load_robot(model)
    data = initial_data(model, robot, scenario)
    refs = References()
    recording = options.record and scenario.record.enabled
    camera = None
    if scenario.camera.enabled:  # images come back only for the frames the recorder logs
        every = max(1, round(scenario.camera.rate_hz / scenario.record.camera_rate_hz))
        camera = CameraSensor(scenario.camera, images_every=every if recording else 0)
    rng = np.random.default_rng([scenario.seed, 1])
    people = People(model, scenario.world, robot) if _has_people(scenario) else None
    recorder = None
    if recording:
        rec_id = recording_id(scenario.name, scenario.seed, json.dumps(to_dict(scenario)))
        recorder = RerunRecorder(options.out_dir / "run.rrd", scenario.record, camera, rec_id,
                                 default_blueprint(), spawn=options.rerun_viewer)  # fmt: skip
    ctx = TaskContext(scenario, model, robot, refs, camera, rng, people, recorder, options.out_dir)
    parts = TASKS[scenario.task](ctx)
    hasher, falls = StateHasher(), FallMonitor()
    handlers: list[Handler] = [ExternalForces(model, scenario.disturbances)]
    handlers += [h for h in (people,) if h is not None]
    handlers += [h for h in (camera,) if h is not None]
    handlers += [*parts.handlers, hasher, falls]
    handlers += [h for h in (recorder,) if h is not None]
    handlers += [extra(ctx, parts) for extra in options.extra_handlers]
    sim = Simulation(model, data, robot, parts.controller, refs, handlers, parts.consumers)
    return Run(scenario, sim, parts, hasher, falls, camera, people)


def _has_people(scenario: Scenario) -> bool:
    return bool(scenario.world.people) and scenario.world.bottle.enabled


def run_scenario(scenario: Scenario, options: RunOptions) -> dict[str, Any]:
    """Run a scenario to the end (or Ctrl-C) and write ``metrics.json`` and ``replay.json``.

    Outputs of an earlier run in the same directory are removed first, so a run that fails
    leaves no stale pair behind for ``sag replay`` to trust; ``metrics.json`` (with the hash)
    is written last.
    """
    for stale in ("metrics.json", "replay.json"):
        (options.out_dir / stale).unlink(missing_ok=True)
    run = assemble(scenario, options)
    timing = SimRunner(run.sim, scenario.sim.duration_s, realtime=scenario.sim.realtime).run(
        options.progress
    )
    metrics = collect_metrics(run, timing)
    options.out_dir.mkdir(parents=True, exist_ok=True)
    write_json(options.out_dir / "replay.json", replay_record(scenario, options.overrides))
    write_json(options.out_dir / "metrics.json", metrics)
    return metrics


def collect_metrics(run: Run, timing: RunTiming) -> dict[str, Any]:
    """The common metrics, then the task's (a task may refine ``success``)."""
    metrics: dict[str, Any] = {
        "scenario": run.scenario.name,
        "seed": run.scenario.seed,
        "sim_time_s": round(timing.sim_time_s, 6),
        "wall_time_s": round(timing.wall_time_s, 3),
        "rtf": round(timing.rtf, 3),
        "interrupted": timing.interrupted,
        "success": None,
        "camera_frames": run.camera.n_frames if run.camera else 0,
    }
    metrics.update(run.falls.metrics())
    if run.people is not None:
        metrics.update(run.people.metrics())
    metrics.update(run.parts.metrics(metrics))
    metrics["state_hash"] = run.hasher.hexdigest
    return metrics


def replay_record(scenario: Scenario, overrides: Sequence[str]) -> dict[str, Any]:
    """Enough to re-simulate bit for bit on the same software versions."""
    import pinocchio
    import proxsuite

    from sag_app._proxsuite import loaded_build

    return {
        "scenario": to_dict(scenario),
        "seed": scenario.seed,
        "overrides": list(overrides),
        "versions": {
            "sag_app": sag_app.__version__,
            "mujoco": mujoco.__version__,
            "pinocchio": pinocchio.__version__,
            "proxsuite": proxsuite.__version__,
            "proxsuite_build": loaded_build(),
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
    }


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write JSON atomically (temp file + rename)."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2, sort_keys=False) + "\n")
    tmp.replace(path)
