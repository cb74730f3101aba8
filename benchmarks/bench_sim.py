"""Wall time per simulated second: bare ``mj_step`` against the sim core, in one run.

Usage: ``python benchmarks/bench_sim.py [--seconds 5] [--scenario settle]``

Rows:
  bare mj_step          the scenario's world, zero controls, nothing else
  sim core, no camera   loop + state snapshot + controller + hash + fall monitor (n/a for the
                        tasks that need the camera: mission, servo)
  sim core + camera     the same with the 640x480 RGB-D camera at 30 Hz (shadows off)
  sim core + recorder   the same with the rerun recording written to a temp dir

For the parts of the full mission pipeline, see ``benchmarks/bench_mission.py``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from sag_app.app import RunOptions, assemble, initial_data  # noqa: E402
from sag_app.errors import ConfigError  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402


def bare_mj_step(scenario_name: str, seconds: float) -> float:
    """Wall seconds per simulated second of plain mj_step on the scenario's world."""
    scenario = load_scenario(scenario_name)
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    n = round(seconds / model.opt.timestep)
    start = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    return (time.perf_counter() - start) / seconds


def sim_core(scenario_name: str, seconds: float, *, camera: bool, record: bool) -> float | None:
    """Wall seconds per simulated second of the full loop (no thread, no pacing); None when the
    scenario's task cannot run that way (it needs the camera)."""
    overrides = [f"camera.enabled={'true' if camera else 'false'}"]
    scenario = load_scenario(scenario_name, overrides)
    with tempfile.TemporaryDirectory() as tmp:
        try:
            run = assemble(scenario, RunOptions(Path(tmp), record=record))
        except ConfigError:
            return None
        run.sim.open()
        n = round(seconds / run.sim.dt)
        start = time.perf_counter()
        for _ in range(n):
            run.sim.step()
        elapsed = time.perf_counter() - start
        run.sim.close()
    return elapsed / seconds


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--scenario", default="settle")
    args = parser.parse_args()
    bare = bare_mj_step(args.scenario, args.seconds)
    rows = [
        ("bare mj_step", bare),
        ("sim core, no camera", sim_core(args.scenario, args.seconds, camera=False, record=False)),
        ("sim core + camera", sim_core(args.scenario, args.seconds, camera=True, record=False)),
        ("sim core + recorder", sim_core(args.scenario, args.seconds, camera=True, record=True)),
    ]
    print(f"scenario {args.scenario}, {args.seconds:.1f} s simulated per row")
    print(f"{'':24} {'wall s / sim s':>14} {'RTF':>7} {'x bare':>7}")
    for name, cost in rows:
        if cost is None:
            print(f"{name:24} {'n/a (the task needs the camera)':>30}")
            continue
        print(f"{name:24} {cost:14.4f} {1 / cost:7.2f} {cost / bare:7.2f}")


if __name__ == "__main__":
    main()
