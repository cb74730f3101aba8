"""Where the full mission's wall time goes: µs per 1 ms tick for each part, against bare mj_step.

Usage: ``python benchmarks/bench_mission.py [--seconds 15] [--scenario sag_bottle]
[--worker process|inline] [--no-untimed]``

First one run without any timer (the headline: its wall µs/tick, RTF and ratio to bare mj_step,
and the process's CPU time), then the timed run below; ``--no-untimed`` skips the first.

Each part is timed twice: wall time (what the RTF is made of; on a shared machine it includes
the time other processes held the core) and CPU time (``time.thread_time`` of the thread doing
the work, the sim thread's, which also ticks the tree in lockstep; steadier under load). The
load average is printed with the table.

The timers cost something themselves: ``time.thread_time`` is a system call (about a
microsecond on this VM, where ``perf_counter`` costs a tenth of that), so a wrapped call costs
~2-3 µs more than it would bare. That cost is measured first (a wrapped no-op, timed from
outside and from inside) and taken out of the figures: from each part the share its own timer
records, and from the controller also the whole cost of the five timers nested inside it (the
dynamics part wraps two calls). What the timers cost in all is the ``timers`` row. The untimed
run also prints the controller's own clock (``WholeBodyController.cost_total_s``:
``perf_counter``, no system call, so wall time).

One lockstep run of the scenario's whole pipeline (tree, camera worker, detector, servo,
locomotion, arm; no recording), each part timed by a thin wrapper around its call; then, in the
same process, bare ``mj_step`` on the same world replaying the run's recorded controls, three
times: the median is the reference of the ratios (one replay on a shared host moved them by up
to 2x). Parts:

  state       the frozen RobotState snapshot (StateReader.read)
  tree        serving the behaviour tree (lockstep: its whole tick, 50 Hz)
  controller  WholeBodyController.compute, glue included; inside it:
  dynamics    RobotDynamics.update + HorizontalFrame.update (once per tick)
  locomotion  the leg layer (trunk wrench, force QP, legs, swing, gait)
  servo       the visual-servo layer (IBVS / look-at, integration, compensation)
  arm         Shelbow + wrist + clipping
  camera      the camera handler on the sim thread: snapshot, hand-over, waiting for results
  handlers    every other handler (monitors, hash, people, disturbances)
  mj_step     MuJoCo's step inside the loop (against "bare mj_step" below: the same call in a
              loop of its own, with the caches to itself)
  timers      what the part timers themselves cost (calls x the measured cost of one)
  rest        the loop's remainder: its own glue and the benchmark's (recording ctrl)
  render, detect  inside the vision worker, per tick of sim time (with the process worker
              they run on another core, in parallel with the sim thread); "vision bound" is
              the RTF the worker alone could keep up with (1 ms of sim over render + detect)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import types
from collections import defaultdict
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sag_app.app import RunOptions, assemble, initial_data  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim import loop as loop_module  # noqa: E402
from sag_app.sim.camera import CameraSensor  # noqa: E402
from sag_app.sim.loop import Handler  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402

Buckets = defaultdict[str, float]

#: the key of :func:`timed`'s call counts in the wall buckets (``calls:<bucket>``)
CALLS = "calls:"


def timed(obj: Any, name: str, bucket: str, buckets: Buckets, cpu: Buckets | None = None) -> None:
    """Replace ``obj.name`` by a wrapper that adds its wall time to ``buckets[bucket]`` (and its
    CPU time, this thread's, to ``cpu[bucket]``), and counts the calls in
    ``buckets["calls:" + bucket]``."""
    inner: Callable[..., Any] = getattr(obj, name)
    cpu_buckets: Buckets = defaultdict(float) if cpu is None else cpu
    clock, cpu_clock = time.perf_counter, time.thread_time
    count = CALLS + bucket

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start, cpu_start = clock(), cpu_clock()
        try:
            return inner(*args, **kwargs)
        finally:
            buckets[bucket] += clock() - start
            cpu_buckets[bucket] += cpu_clock() - cpu_start
            buckets[count] += 1

    setattr(obj, name, wrapper)


def timer_cost(n: int = 20000, repeats: int = 5) -> tuple[tuple[float, float], tuple[float, float]]:
    """What one :func:`timed` wrapper costs [s], (wall, CPU): as seen from outside it (the
    whole cost, which an enclosing timer counts) and as its own reading of a no-op (the part
    it adds to its own bucket). Best of ``repeats`` loops of ``n`` calls."""
    target = types.SimpleNamespace(noop=lambda: None)
    bare = target.noop
    outside: list[tuple[float, float]] = []
    inside: list[tuple[float, float]] = []
    for _ in range(repeats):
        buckets: Buckets = defaultdict(float)
        cpu: Buckets = defaultdict(float)
        target.noop = bare
        timed(target, "noop", "noop", buckets, cpu)
        call = target.noop
        start, cpu_start = time.perf_counter(), time.thread_time()
        for _ in range(n):
            call()
        wall, cpu_time = time.perf_counter() - start, time.thread_time() - cpu_start
        start, cpu_start = time.perf_counter(), time.thread_time()
        for _ in range(n):
            bare()
        wall -= time.perf_counter() - start
        cpu_time -= time.thread_time() - cpu_start
        outside.append((wall / n, cpu_time / n))
        inside.append((buckets["noop"] / n, cpu["noop"] / n))
    return min(outside), min(inside)


class _Proxy(types.ModuleType):
    """The ``mujoco`` module with ``mj_step`` replaced (for the loop's module only)."""

    def __init__(self, mj_step: Callable[..., Any]) -> None:
        super().__init__("mujoco")
        self.mj_step = mj_step

    def __getattr__(self, name: str) -> Any:
        return getattr(mujoco, name)


def instrument(run: Any, buckets: Buckets, cpu: Buckets) -> None:
    """Wrap every part of the assembled run."""
    sim, wbc = run.sim, run.sim.controller
    timed(sim.reader, "read", "state", buckets, cpu)
    timed(wbc.dyn, "update", "dynamics", buckets, cpu)
    timed(wbc.hf, "update", "dynamics", buckets, cpu)
    timed(wbc.legs, "compute", "locomotion", buckets, cpu)
    timed(wbc.arm, "compute", "arm", buckets, cpu)
    if wbc.servo is not None:
        timed(wbc.servo, "compute", "servo", buckets, cpu)
    timed(wbc, "compute", "wbc", buckets, cpu)  # the whole controller, glue included
    # the loop calls mujoco.mj_step through its module's ``mujoco`` name: a proxy module there
    step_only = types.SimpleNamespace(mj_step=mujoco.mj_step)
    timed(step_only, "mj_step", "mj_step", buckets, cpu)
    loop_module.mujoco = _Proxy(step_only.mj_step)  # type: ignore[assignment]
    for consumer in sim.consumers:  # lockstep: the tree ticks inside serve, on the sim thread
        timed(consumer, "serve", "tree", buckets, cpu)
    for handler in sim.handlers:
        bucket = "camera" if isinstance(handler, CameraSensor) else "handlers"
        for hook in ("after_step", "before_step"):  # the loop skips Handler's no-op defaults
            if getattr(getattr(handler, hook), "__func__", None) is not getattr(Handler, hook):
                timed(handler, hook, bucket, buckets, cpu)


def mission_run(
    scenario_name: str,
    seconds: float,
    worker: str,
    timers: bool = True,
    extra: Sequence[str] = (),
) -> tuple[Buckets, Buckets, float, float, Any]:
    """Time the pipeline; returns the wall and CPU buckets [s], the loop's wall and CPU time [s]
    and the run. Without ``timers`` no part is wrapped (the buckets stay empty) and the CPU time
    is this process's: the sim thread, which also ticks the tree (the vision worker is another).
    ``extra``: more ``key=value`` overrides of the scenario."""
    overrides = [f"sim.duration_s={seconds}", f"camera.worker={worker}", *extra]
    scenario = load_scenario(scenario_name, overrides)
    buckets: Buckets = defaultdict(float)
    cpu: Buckets = defaultdict(float)
    with tempfile.TemporaryDirectory() as tmp:
        run = assemble(scenario, RunOptions(Path(tmp), record=False))
        if timers:
            instrument(run, buckets, cpu)
        sim = run.sim
        cpu_clock = time.thread_time if timers else time.process_time
        controls = np.zeros((round(seconds / sim.dt), sim.model.nu))
        sim.open()
        try:
            start, cpu_start = time.perf_counter(), cpu_clock()
            for k in range(len(controls)):
                sim.step()
                controls[k] = sim.data.ctrl
            wall = time.perf_counter() - start
            cpu_total = cpu_clock() - cpu_start
        finally:
            sim.close()
            loop_module.mujoco = mujoco
    run.controls = controls
    return buckets, cpu, wall, cpu_total, run


def bare_replay(scenario_name: str, controls: np.ndarray) -> tuple[float, float]:
    """Wall and CPU time [s] of plain mj_step on the same world with the recorded controls."""
    scenario = load_scenario(scenario_name)
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    start, cpu_start = time.perf_counter(), time.thread_time()
    for ctrl in controls:
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)
    return time.perf_counter() - start, time.thread_time() - cpu_start


#: the sim thread's parts, in loop order; "controller" is the whole-body controller's call with
#: its glue (the layers' input, the gripper, the command vector), "timers" what the part timers
#: themselves cost, "rest" what is left of the loop: its own glue
SIM_PARTS = ("state", "tree", "controller", "camera", "handlers", "mj_step", "timers", "rest")
CONTROLLER_PARTS = ("dynamics", "locomotion", "servo", "arm")
BARE_REPEATS = 3  # bare mj_step replays; the median is the reference of every ratio


def main() -> None:
    """Print the per-part table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--scenario", default="sag_bottle")
    parser.add_argument("--worker", choices=("process", "inline"), default="process")
    parser.add_argument(
        "--no-untimed", action="store_true", help="skip the second run without the part timers"
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="override a scenario parameter (repeatable), e.g. camera.roi_render=false",
    )  # fmt: skip
    args = parser.parse_args()
    untimed = None
    if not args.no_untimed:  # first: the headline RTF without the timers' own cost
        _, _, u_wall, u_cpu, u_run = mission_run(
            args.scenario, args.seconds, args.worker, False, args.set
        )
        wbc = u_run.sim.controller
        untimed = (u_wall, u_cpu, wbc.cost_total_s / max(1, wbc.n_ticks))
    outside, inside = timer_cost()
    buckets, cpu, wall, cpu_total, run = mission_run(
        args.scenario, args.seconds, args.worker, True, args.set
    )
    n = len(run.controls)
    # bare mj_step three times, the median: a single replay on a shared host moved by up to 2x
    # between runs minutes apart (23.5 against 36-37 µs), and the ratios with it
    bares = sorted(bare_replay(args.scenario, run.controls) for _ in range(BARE_REPEATS))
    bare, bare_cpu = bares[len(bares) // 2]
    camera = run.camera
    calls = {k[len(CALLS) :]: v for k, v in buckets.items() if k.startswith(CALLS)}
    calls["controller"] = calls.pop("wbc", 0.0)
    for k in list(buckets):
        if k.startswith(CALLS):
            del buckets[k]
    nested = sum(calls.get(p, 0.0) for p in CONTROLLER_PARTS)
    for b, total, full, own in ((buckets, wall, outside[0], inside[0]),
                                (cpu, cpu_total, outside[1], inside[1])):  # fmt: skip
        b["controller"] = b.pop("wbc", 0.0) - nested * full
        for part, count in calls.items():  # each timer's own share of its reading
            b[part] -= count * own
        b["timers"] = sum(calls.values()) * full
        b["rest"] = total - sum(b[p] for p in SIM_PARTS if p != "rest")
    us = {k: 1e6 * v / n for k, v in buckets.items()}
    us_cpu = {k: 1e6 * v / n for k, v in cpu.items()}
    print(f"scenario {args.scenario}, {args.seconds:.1f} s of sim ({n} ticks)", end="")
    print(f", vision worker: {args.worker}, load average {os.getloadavg()[0]:.2f}")
    cost = f"{1e6 * outside[0]:.2f} µs wall, {1e6 * outside[1]:.2f} µs CPU"
    print(f"timer cost per wrapped call: {cost} ({1e6 * inside[1]:.2f} µs of it in its own", end="")
    print(" reading): taken out of every part")
    print(f"{'part':14} {'wall µs/tick':>12} {'share':>7} {'CPU µs/tick':>12}")

    def row(part: str, indent: str = "") -> None:
        w, c = us.get(part, 0.0), us_cpu.get(part, 0.0)
        print(f"{indent + part:14} {w:12.1f} {w / (1e6 * wall / n):7.1%} {c:12.1f}")

    for part in SIM_PARTS:
        row(part)
        if part == "controller":
            for sub in CONTROLLER_PARTS:
                row(sub, "  ")
    if camera is not None:
        print(f"{'render':14} {1e6 * camera.render_s / n:12.1f}   (vision worker, its own core)")
        print(f"{'detect':14} {1e6 * camera.detect_s / n:12.1f}   (vision worker, its own core)")
        print(
            f"{'':14} {camera.n_roi_only} of {camera.n_frames} frames rendered in their "
            f"region of interest alone, {camera.n_probe_only} settled by the coarse probe"
        )
        vision_us = 1e6 * (camera.render_s + camera.detect_s) / n
        if vision_us > 0.0:  # the worker alone keeps up with at most this RTF
            print(f"{'vision bound':14} {'RTF':>8} {1e3 / vision_us:.2f}   (render + detect, wall)")
    print(f"{'total':14} {1e6 * wall / n:12.1f} {'':7} {1e6 * cpu_total / n:12.1f}")
    print(f"{'bare mj_step':14} {1e6 * bare / n:12.1f} {'':7} {1e6 * bare_cpu / n:12.1f}", end="")
    spread = ", ".join(f"{1e6 * b[0] / n:.1f}" for b in bares)
    print(f"   (median of {BARE_REPEATS} replays: {spread} µs wall)")
    print(f"RTF {args.seconds / wall:.2f}   x bare mj_step {wall / bare:.1f}", end="")
    print(f"   (CPU: RTF {args.seconds / cpu_total:.2f}, x bare {cpu_total / bare_cpu:.1f})")
    if untimed is not None:
        u_wall, u_cpu, u_controller = untimed
        rtf, x_bare = args.seconds / u_wall, u_wall / bare
        print(f"untimed run: {1e6 * u_wall / n:.1f} µs/tick, RTF {rtf:.2f}", end="")
        print(f"   x bare mj_step {x_bare:.1f}   (process CPU {1e6 * u_cpu / n:.1f} µs/tick)")
        print(f"{'':13}controller {1e6 * u_controller:.1f} µs/tick (wall, its own clock)")


if __name__ == "__main__":
    main()
