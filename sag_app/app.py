"""Assemble a run from a scenario: world, robot, task, handlers; run it; write its outputs.

Outputs in the run directory, staged beside it and moved into place when the run has finished
or was interrupted or failed mid-simulation (:mod:`sag_app.outputs`; a run that fails to start
leaves an earlier run's files as they were):

* ``metrics.json``: scenario, seed, sim/wall time, RTF, ``fell``, ``success``, ``state_hash`` and
  the task's own metrics;
* ``replay.json``: what is needed to re-simulate (scenario table, seed, overrides, versions);
* ``run.rrd``: the rerun recording (unless disabled);
* the task's plots (``*.png``).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import platform
import signal
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sag_app.config import to_dict  # noqa: E402
from sag_app.control.gait import GaitSchedule  # noqa: E402
from sag_app.control.references import References  # noqa: E402
from sag_app.errors import OutputError, SimulationError  # noqa: E402
from sag_app.fingerprints import fingerprints  # noqa: E402
from sag_app.outputs import publish, staging_dir, write_json  # noqa: E402
from sag_app.robot.model import RobotModel, load_robot  # noqa: E402
from sag_app.scenario import Scenario, Task  # noqa: E402
from sag_app.sensing.metrics import EstimateMetrics  # noqa: E402
from sag_app.sensing.pipeline import SensedState  # noqa: E402
from sag_app.sim.actuators import TorqueDelay, apply_joint_friction  # noqa: E402
from sag_app.sim.camera import CameraSensor  # noqa: E402
from sag_app.sim.disturbance import ExternalForces  # noqa: E402
from sag_app.sim.faults import FaultInjector  # noqa: E402
from sag_app.sim.loop import Handler, Simulation  # noqa: E402
from sag_app.sim.monitor import FallMonitor  # noqa: E402
from sag_app.sim.object_params import detector_config  # noqa: E402
from sag_app.sim.people import People  # noqa: E402
from sag_app.sim.runner import ProgressFn, RunTiming, SimRunner  # noqa: E402
from sag_app.sim.state_hash import StateHasher  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402
from sag_app.tasks import locomotion_task as locomotion  # noqa: E402
from sag_app.tasks import mission_task as mission
from sag_app.tasks import servo, settle
from sag_app.tasks.base import TaskContext, TaskParts  # noqa: E402
from sag_app.version import __version__  # noqa: E402

if TYPE_CHECKING:  # the recording's modules (rerun: ~0.5 s) load only when a run records
    from sag_app.sim.recorder import RerunRecorder

log = logging.getLogger(__name__)
_mujoco_log = logging.getLogger("sag.mujoco")


def _log_mujoco_warning(message: str) -> None:
    _mujoco_log.warning("%s", message.strip())


# MuJoCo's warnings go to our logger (its default also writes MUJOCO_LOG.TXT into the cwd)
mujoco.set_mju_user_warning(_log_mujoco_warning)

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
    publish_interrupted: bool = True  # move an interrupted run's files into out_dir too
    # spawn the vision worker process while the run is built (it imports meanwhile); only for
    # a run that is then simulated, which closes it (run_scenario sets it)
    start_vision: bool = False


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
    recorder: RerunRecorder | None = None
    faults: FaultInjector | None = None
    estimate: EstimateMetrics | None = None


def initial_data(model: mujoco.MjModel, robot: RobotModel, scenario: Scenario) -> mujoco.MjData:
    """MjData with the robot standing (its ``standing`` keyframe), yawed and perturbed with the
    scenario's generator."""
    data = mujoco.MjData(model)
    robot.set_standing(data)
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
    model = build_world(scenario.world, scenario.sim.timestep_s, scenario.faults)
    robot = load_robot(model)
    data = initial_data(model, robot, scenario)
    refs = References()
    recording = options.record and scenario.record.enabled
    camera = None
    if scenario.camera.enabled:  # images come back only for the frames the recorder logs
        every = max(1, round(scenario.camera.rate_hz / scenario.record.camera_rate_hz))
        noise = None  # the camera's noise and dropped frames draw from the run's seed
        if not scenario.sensing.ideal:
            noise = dataclasses.replace(scenario.sensing.camera, seed=scenario.seed)
        camera = CameraSensor(
            scenario.camera,
            images_every=every if recording else 0,
            detector=detector_config(scenario.target),
            noise=noise,
        )
        if options.start_vision:
            camera.start_early()
    rng = np.random.default_rng([scenario.seed, 1])
    people = None
    if _has_people(scenario):  # a camera cannot react to a throw before its first image arrives
        reaction = scenario.camera.latency_frames / scenario.camera.rate_hz
        people = People(model, scenario.world, robot, reaction_s=reaction)
    recorder = _recorder(scenario, options, camera) if recording else None
    ctx = TaskContext(scenario, model, robot, refs, camera, rng, people, recorder, options.out_dir)
    parts = TASKS[scenario.task](ctx)
    hasher, falls = StateHasher(), FallMonitor()
    sensing, plant = _sensing(scenario, model, robot)
    faults = FaultInjector(robot, scenario.faults, scenario.seed)
    if camera is not None and faults.faults:
        camera.frame_filter = faults.sense_frame
    # the plant's torque delay first: actuator faults act on the torque that reaches the joint
    handlers: list[Handler] = [*plant, ExternalForces(model, scenario.disturbances), faults]
    handlers += [h for h in (people,) if h is not None]
    handlers += [h for h in (camera,) if h is not None]
    handlers += [*parts.handlers, hasher, falls]
    if recorder is not None and faults.faults:
        from sag_app.sim.fault_log import FaultLog

        handlers.append(FaultLog(recorder, faults))
    handlers += [h for h in (recorder,) if h is not None]
    handlers += [extra(ctx, parts) for extra in options.extra_handlers]
    if sensing is not None:
        sensing.stance_prior = _gait_stance(parts.controller)
    sim = Simulation(model, data, robot, parts.controller, refs, handlers, parts.consumers, sensing)
    return Run(
        scenario, sim, parts, hasher, falls, camera, people, recorder, faults, plant_metrics(plant)
    )


def _recorder(
    scenario: Scenario, options: RunOptions, camera: CameraSensor | None
) -> RerunRecorder:
    """The run's recorder (the recording's modules are imported here, when a run records)."""
    from sag_app.sim.blueprint import default_blueprint
    from sag_app.sim.recorder import RerunRecorder, recording_id

    rec_id = recording_id(scenario.name, scenario.seed, json.dumps(to_dict(scenario)))
    return RerunRecorder(options.out_dir / "run.rrd", scenario.record, camera, rec_id,
                         default_blueprint, spawn=options.rerun_viewer)  # fmt: skip


def _sensing(
    scenario: Scenario, model: mujoco.MjModel, robot: RobotModel
) -> tuple[SensedState | None, list[Handler]]:
    """The robot's sensors and estimator and the plant's drives, unless ``sensing.ideal``.

    The plant's joint friction is written onto ``model`` here (after the controller's model
    was built from the robot file, so the controller does not know it).
    """
    if scenario.sensing.ideal:
        return None, []
    apply_joint_friction(model, scenario.actuators)
    plant: list[Handler] = [EstimateMetrics()]
    if scenario.actuators.delay_ticks > 0:
        plant.insert(0, TorqueDelay(scenario.actuators.delay_ticks))
    rng = np.random.default_rng([scenario.seed, 2])  # the sensors' stream of the run's seed
    return SensedState(scenario.sensing, robot, rng), plant


def _gait_stance(controller: object) -> np.ndarray | None:
    """The scheduled stance flags of the task's gait, when its controller walks."""
    for owner in ("legs", "loco"):
        gait = getattr(getattr(controller, owner, None), "gait", None)
        if isinstance(gait, GaitSchedule):
            return gait.stance
    return None


def plant_metrics(plant: Sequence[Handler]) -> EstimateMetrics | None:
    """The estimate's error metrics among the plant handlers, if sensing is on."""
    return next((h for h in plant if isinstance(h, EstimateMetrics)), None)


def _has_people(scenario: Scenario) -> bool:
    return bool(scenario.world.people) and scenario.world.bottle.enabled


def run_scenario(scenario: Scenario, options: RunOptions) -> dict[str, Any]:
    """Run a scenario to the end (or a stop signal) and publish its outputs into ``out_dir``.

    The run writes into a staging directory beside ``out_dir`` (checked writable before the
    simulation starts); its files replace an earlier run's only once it has finished, or was
    interrupted and ``options.publish_interrupted``, or failed mid-simulation (then with an
    ``error`` in ``metrics.json``, and the error re-raised). A bad input found while assembling
    leaves ``out_dir`` as it was.
    """
    with staging_dir(options.out_dir) as staging:
        run = assemble(scenario, dataclasses.replace(options, out_dir=staging, start_vision=True))
        runner = SimRunner(run.sim, scenario.sim.duration_s, realtime=scenario.sim.realtime)
        try:
            timing = runner.run(options.progress)
        except SimulationError as exc:
            if run.sim.tick > 0:  # it failed on the way, not while starting
                _publish_failed(run, runner.timing(), exc, staging, options)
            raise
        metrics = collect_metrics(run, timing)
        if timing.interrupted and not options.publish_interrupted:
            return metrics
        incomplete = run.recorder.incomplete if run.recorder is not None else None
        if incomplete is not None:
            metrics["recording_incomplete"] = incomplete
        unwritten = _write_run_files(staging, metrics, replay_record(scenario, options.overrides))
        publish(staging, options.out_dir)
    problems = [p for p in (incomplete, unwritten) if p is not None]
    if problems:
        raise OutputError(f"the simulation finished (t = {timing.sim_time_s:.3f} s) but "
                          f"{'; '.join(problems)}; the rest is in {options.out_dir}/")  # fmt: skip
    return metrics


def _write_run_files(staging: Path, metrics: dict[str, Any], replay: dict[str, Any]) -> str | None:
    """Write ``replay.json`` and ``metrics.json``; what could not be written, or None."""
    for name, payload in (("replay.json", replay), ("metrics.json", metrics)):
        try:
            write_json(staging / name, payload)
        except OSError as exc:  # a full disk, a file-size limit: publish what was written
            (staging / (name + ".tmp")).unlink(missing_ok=True)
            return f"{name} could not be written ({exc.strerror})"
    return None


def _publish_failed(
    run: Run, timing: RunTiming, exc: SimulationError, staging: Path, options: RunOptions
) -> None:
    """Publish what a run that failed mid-simulation wrote, with ``error`` in its metrics.

    The handlers were closed (the recording's footer written) before the error reached here,
    so the files are whole; they describe the run up to ``sim_time_s``.
    """
    try:
        metrics = collect_metrics(run, timing)
    except Exception as inner:  # noqa: BLE001 - a broken task must not hide the first error
        log.warning("the failed run's task metrics are missing: %r", inner)
        metrics = {"scenario": run.scenario.name, "seed": run.scenario.seed,
                   "sim_time_s": round(timing.sim_time_s, 6)}  # fmt: skip
    metrics["success"] = False
    metrics["error"] = str(exc)
    write_json(staging / "replay.json", replay_record(run.scenario, options.overrides))
    write_json(staging / "metrics.json", metrics)
    publish(staging, options.out_dir)
    log.error("the run's files up to t = %.3f s are in %s/ (metrics.json has the error)",
              timing.sim_time_s, options.out_dir)  # fmt: skip


def collect_metrics(run: Run, timing: RunTiming) -> dict[str, Any]:
    """The common metrics, then the task's (a task may refine ``success``)."""
    diverged_at = run.falls.diverged_time_s  # MuJoCo rewinds its clock when it resets
    sim_time_s = timing.sim_time_s if diverged_at is None else diverged_at
    metrics: dict[str, Any] = {
        "scenario": run.scenario.name,
        "seed": run.scenario.seed,
        "sim_time_s": round(sim_time_s, 6),
        "wall_time_s": round(timing.wall_time_s, 3),
        "rtf": round(sim_time_s / timing.wall_time_s if timing.wall_time_s > 0 else 0.0, 3),
        "interrupted": timing.interrupted,
        "stop_signal": signal_name(timing.stop_signal),
        "success": None,
        "camera_frames": run.camera.n_frames if run.camera else 0,
        "camera_dropped_frames": run.camera.n_dropped if run.camera else 0,
    }
    metrics.update(run.falls.metrics())
    if run.faults is not None:
        metrics.update(run.faults.metrics())
    if run.people is not None:
        metrics.update(run.people.metrics())
    metrics["sensing"] = "ideal" if run.estimate is None else "realistic"
    if run.estimate is not None:
        metrics["estimate"] = run.estimate.metrics()
    metrics.update(run.parts.metrics(metrics))
    if run.falls.diverged:
        metrics["success"] = False
    metrics["state_hash"] = run.hasher.hexdigest
    return metrics


def signal_name(signum: int | None) -> str | None:
    """``"SIGINT"`` for ``signal.SIGINT``; None for None."""
    return None if signum is None else signal.Signals(signum).name


def replay_record(scenario: Scenario, overrides: Sequence[str]) -> dict[str, Any]:
    """Enough to re-simulate bit for bit on the same software versions, with fingerprints."""
    record: dict[str, Any] = {
        "scenario": to_dict(scenario),
        "seed": scenario.seed,
        "overrides": list(overrides),
        "versions": software_versions(),
    }
    record["fingerprints"] = fingerprints(record, scenario)
    return record


def software_versions() -> dict[str, str]:
    """Versions of everything that decides a trajectory's last bit."""
    import pinocchio
    import proxsuite

    from sag_app._proxsuite import loaded_build

    return {
        "sag_app": __version__,
        "mujoco": mujoco.__version__,
        "pinocchio": pinocchio.__version__,
        "proxsuite": proxsuite.__version__,
        "proxsuite_build": loaded_build(),
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
