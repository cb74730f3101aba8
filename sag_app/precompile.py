"""``sag compile``: fill numba's cache of the hot path's kernels before the first run.

The kernels (:mod:`sag_app.compiled`) compile on their first call for the argument types they
get, so the surest way to compile every one for the types the runs pass is to run what the runs
run: short headless runs (no recording) of scenarios that, between them, call every kernel,
each in its own process. The mission runs first, alone (it compiles most kernels; two processes
compiling the same kernel side by side would both pay for it), then the others, as many at a
time as ``jobs``, which load those from the cache and compile the few they add. The compiled
code lands in numba's cache beside the sources, where every later process loads it. A kernel
none of them calls still compiles at its first call, as before.
"""

from __future__ import annotations

import multiprocessing as mp
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

#: (scenario, simulated seconds, overrides): the mission reaches the estimator's, the
#: controller's and the servo's kernels at once; the trot (from 1 s) the swing planner's; the
#: servo scenario the servo's compensation of the base motion; a stand with the force QP's
#: closed form off the leg law the controller calls after a solve
RUNS: tuple[tuple[str, float, tuple[str, ...]], ...] = (
    ("sag_bottle", 0.1, ()),
    ("trot_in_place", 1.3, ()),
    ("servo_disturbance", 0.6, ()),
    ("trot_in_place", 0.05, ("locomotion.qp.unconstrained_first=false",)),
)
FIRST = 1  # the runs made alone, before the others


@dataclass(frozen=True)
class CompileReport:
    """What ``sag compile`` did.

    Attributes:
        kernels: every kernel -> the signatures the runs compiled for it or loaded from the
            cache when calling it from Python (0: called only from inside other kernels, whose
            compiled code holds it, or not at all).
        wall_s: wall time [s].
    """

    kernels: dict[str, int]
    wall_s: float


def _run(name: str, duration_s: float, overrides: tuple[str, ...]) -> dict[str, int]:
    """One short headless run; the kernels this process compiled or loaded."""
    from sag_app.app import RunOptions, run_scenario
    from sag_app.compiled import kernels
    from sag_app.scenario import load_scenario

    scenario = load_scenario(name, [f"sim.duration_s={duration_s}", *overrides])
    with tempfile.TemporaryDirectory(prefix="sag-compile-") as out:
        run_scenario(scenario, RunOptions(Path(out) / name, record=False))
    return kernels()


def precompile(jobs: int) -> CompileReport:
    """Run :data:`RUNS` (the first alone, then the others ``jobs`` at a time) and gather
    their kernels."""
    start = time.perf_counter()
    found: dict[str, int] = {}
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=ctx) as pool:
        for stage in (RUNS[:FIRST], RUNS[FIRST:]):
            futures = [pool.submit(_run, *run) for run in stage]
            for future in futures:
                for kernel, n in future.result().items():
                    found[kernel] = max(found.get(kernel, 0), n)
    return CompileReport(found, time.perf_counter() - start)
