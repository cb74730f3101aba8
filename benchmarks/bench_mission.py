"""Where the full mission's wall time goes: µs per 1 ms tick for each part, against bare mj_step.

Usage: ``python benchmarks/bench_mission.py [--seconds 15] [--scenario sag_bottle]
[--worker process|inline]``

One lockstep run of the scenario's whole pipeline (tree, camera worker, detector, servo,
locomotion, arm; no recording), each part timed by a thin wrapper around its call; then, in the
same process, bare ``mj_step`` on the same world replaying the run's recorded controls. Parts:

  state       the frozen RobotState snapshot (StateReader.read)
  dynamics    RobotDynamics.update + HorizontalFrame.update (once per tick)
  locomotion  the leg layer (trunk wrench, force QP, legs, swing, gait)
  servo       the visual-servo layer (IBVS / look-at, integration, compensation)
  arm         Shelbow + wrist + clipping
  tree        serving the behaviour tree (lockstep: its whole tick, 50 Hz)
  camera      the camera handler on the sim thread: snapshot, hand-over, waiting for results
  handlers    every other handler (monitors, hash, people, disturbances)
  mj_step     the loop's remainder: mj_step and the loop's own glue
  render, detect  inside the vision worker, per tick of sim time (with the process worker
              they run on another core, in parallel with the sim thread)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sag_app.app import RunOptions, assemble, initial_data  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.camera import CameraSensor  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402

Buckets = defaultdict[str, float]


def timed(obj: Any, name: str, bucket: str, buckets: Buckets) -> None:
    """Replace ``obj.name`` by a wrapper that adds its wall time to ``buckets[bucket]``."""
    inner: Callable[..., Any] = getattr(obj, name)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            buckets[bucket] += time.perf_counter() - start

    setattr(obj, name, wrapper)


def instrument(run: Any, buckets: Buckets) -> None:
    """Wrap every part of the assembled run."""
    sim, wbc = run.sim, run.sim.controller
    timed(sim.reader, "read", "state", buckets)
    timed(wbc.dyn, "update", "dynamics", buckets)
    timed(wbc.hf, "update", "dynamics", buckets)
    timed(wbc.legs, "compute", "locomotion", buckets)
    timed(wbc.arm, "compute", "arm", buckets)
    if wbc.servo is not None:
        timed(wbc.servo, "compute", "servo", buckets)
    for consumer in sim.consumers:
        timed(consumer, "serve", "tree", buckets)
    for handler in sim.handlers:
        bucket = "camera" if isinstance(handler, CameraSensor) else "handlers"
        timed(handler, "after_step", bucket, buckets)
        timed(handler, "before_step", bucket, buckets)


def mission_run(scenario_name: str, seconds: float, worker: str) -> tuple[Buckets, float, Any]:
    """Time the pipeline; returns the buckets [s], the loop's wall time [s] and the run."""
    overrides = [f"sim.duration_s={seconds}", f"camera.worker={worker}"]
    scenario = load_scenario(scenario_name, overrides)
    buckets: Buckets = defaultdict(float)
    with tempfile.TemporaryDirectory() as tmp:
        run = assemble(scenario, RunOptions(Path(tmp), record=False))
        instrument(run, buckets)
        sim = run.sim
        controls = np.zeros((round(seconds / sim.dt), sim.model.nu))
        sim.open()
        try:
            start = time.perf_counter()
            for k in range(len(controls)):
                sim.step()
                controls[k] = sim.data.ctrl
            wall = time.perf_counter() - start
        finally:
            sim.close()
    run.controls = controls
    return buckets, wall, run


def bare_replay(scenario_name: str, controls: np.ndarray) -> float:
    """Wall time [s] of plain mj_step on the same world with the recorded controls."""
    scenario = load_scenario(scenario_name)
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    start = time.perf_counter()
    for ctrl in controls:
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)
    return time.perf_counter() - start


def main() -> None:
    """Print the per-part table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--scenario", default="sag_bottle")
    parser.add_argument("--worker", choices=("process", "inline"), default="process")
    args = parser.parse_args()
    buckets, wall, run = mission_run(args.scenario, args.seconds, args.worker)
    n = len(run.controls)
    bare = bare_replay(args.scenario, run.controls)
    camera = run.camera
    buckets["mj_step"] = wall - sum(buckets.values())
    us = {k: 1e6 * v / n for k, v in buckets.items()}
    print(f"scenario {args.scenario}, {args.seconds:.1f} s of sim ({n} ticks)", end="")
    print(f", vision worker: {args.worker}")
    print(f"{'part':12} {'µs/tick':>9} {'share':>7}")
    order = ("state", "dynamics", "locomotion", "servo", "arm", "tree", "camera", "handlers")
    for part in (*order, "mj_step"):
        print(f"{part:12} {us.get(part, 0.0):9.1f} {us.get(part, 0.0) / (1e6 * wall / n):7.1%}")
    wbc = sum(us.get(p, 0.0) for p in ("dynamics", "locomotion", "servo", "arm"))
    print(f"{'controller':12} {wbc:9.1f}   (dynamics + locomotion + servo + arm)")
    if camera is not None:
        print(f"{'render':12} {1e6 * camera.render_s / n:9.1f}   (vision worker)")
        print(f"{'detect':12} {1e6 * camera.detect_s / n:9.1f}   (vision worker)")
    total = 1e6 * wall / n
    print(f"{'total':12} {total:9.1f}")
    print(f"{'bare mj_step':12} {1e6 * bare / n:9.1f}")
    print(f"RTF {args.seconds / wall:.2f}   x bare mj_step {wall / bare:.1f}")


if __name__ == "__main__":
    main()
