"""``sag bench``: Monte-Carlo runs of one scenario over seeds and sampled parameters.

Run ``i`` gets ``seed = seed0 + i`` and, for every ``--vary KEY=LO:HI``, a value drawn uniformly
between LO and HI (numbers, or arrays of numbers drawn element-wise) from a generator seeded by
``seed0``: the same command plans the same runs. Every planned scenario is validated before the
first run starts. The runs are independent lockstep simulations, spread over worker processes;
each writes its ``metrics.json`` and ``replay.json`` into ``OUT/run_NNN/`` (``sag replay`` works
on them), and ``OUT/bench.json`` holds the plan, the per-run outcomes and the statistics.
"""

from __future__ import annotations

import math
import multiprocessing
import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sag_app.config import parse_value
from sag_app.errors import ConfigError, SagError

# metrics summarised over the runs when a scenario reports them
SUMMARISED = (
    "time_to_grasp_s",
    "max_lift_m",
    "in_fov_fraction",
    "in_fov_fraction_flight",
    "feature_err_rms",
    "sim_time_s",
    "wall_time_s",
)
KEPT = ("success", "fell", "qp_failures", "state_hash", *SUMMARISED)


@dataclass(frozen=True)
class Variation:
    """A scenario key drawn uniformly in [lo, hi] (scalars, or arrays element-wise)."""

    key: str
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    is_array: bool

    def sample(self, rng: np.random.Generator) -> str:
        """One ``key=value`` override."""
        values = rng.uniform(np.array(self.lo), np.array(self.hi))
        text = ", ".join(f"{v:.6g}" for v in values)
        return f"{self.key}=[{text}]" if self.is_array else f"{self.key}={text}"


def parse_variation(spec: str) -> Variation:
    """Parse ``KEY=LO:HI``, e.g. ``world.robot_yaw=-0.5:0.5`` or ``world.stool.pos=[1,0]:[2,1]``.

    Raises:
        ConfigError: not of that form, not numbers, shapes differ, or LO > HI.
    """
    key, sep, rest = spec.partition("=")
    lo_text, sep2, hi_text = rest.partition(":")
    if not (sep and sep2 and key.strip()):
        raise ConfigError(f"--vary {spec!r}: expected KEY=LO:HI")
    lo, hi = parse_value(spec, lo_text, "--vary"), parse_value(spec, hi_text, "--vary")
    lo_t, hi_t = _numbers(spec, lo), _numbers(spec, hi)
    if len(lo_t) != len(hi_t) or isinstance(lo, list) != isinstance(hi, list):
        raise ConfigError(f"--vary {spec!r}: LO and HI must have the same shape")
    if any(a > b for a, b in zip(lo_t, hi_t, strict=True)):
        raise ConfigError(f"--vary {spec!r}: LO must not exceed HI")
    return Variation(key.strip(), lo_t, hi_t, isinstance(lo, list))


def plan_runs(
    runs: int, seed0: int, variations: Sequence[Variation], overrides: Sequence[str]
) -> list[list[str]]:
    """The overrides of every run (fixed overrides first, then seed and sampled values)."""
    if runs < 1:
        raise ConfigError(f"--runs must be >= 1, got {runs}")
    rng = np.random.default_rng(seed0)
    plan = []
    for i in range(runs):
        sampled = [v.sample(rng) for v in variations]
        plan.append([*overrides, f"seed={seed0 + i}", *sampled])
    return plan


def run_bench(
    scenario: str,
    plan: Sequence[Sequence[str]],
    out_dir: Path,
    jobs: int,
    report: Callable[[int, dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Validate every planned run, run them on ``jobs`` processes, write ``bench.json``."""
    from sag_app.scenario import load_scenario

    for overrides in plan:
        load_scenario(scenario, overrides)  # raises ConfigError before anything runs
    out_dir.mkdir(parents=True, exist_ok=True)
    tasks = [(scenario, list(o), str(out_dir / f"run_{i:03d}")) for i, o in enumerate(plan)]
    results: list[dict[str, Any]] = [{} for _ in tasks]
    context = multiprocessing.get_context("spawn")  # fresh interpreters: no forked GL state
    with ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=context) as pool:
        futures = [pool.submit(_run_one, *t) for t in tasks]
        for i, future in enumerate(futures):
            try:
                outcome = future.result()
            except SagError as exc:  # a failed simulation is an outcome, not the bench's end
                outcome = {"error": f"{type(exc).__name__}: {exc}"}
            results[i] = {"run": i, "overrides": list(plan[i]), **outcome}
            if report is not None:
                report(i, results[i])
    summary = {"scenario": scenario, "runs": results, "stats": summarise(results)}
    from sag_app.app import write_json

    write_json(out_dir / "bench.json", summary)
    return summary


def summarise(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Success, fall and error counts, and mean/std/min/max of every summarised metric."""
    n = len(results)
    successes = sum(1 for r in results if r.get("success") is True)
    scored = any(r.get("success") is not None for r in results)  # None: the task has no goal
    out: dict[str, Any] = {
        "n": n,
        "success": successes if scored else None,
        "success_rate": successes / n if n and scored else None,
        "fell": sum(1 for r in results if r.get("fell") is True),
        "errors": sum(1 for r in results if "error" in r),
    }
    for key in SUMMARISED:
        values = [float(r[key]) for r in results if isinstance(r.get(key), int | float)]
        values = [v for v in values if math.isfinite(v)]
        if values:
            out[key] = {
                "mean": statistics.fmean(values),
                "std": statistics.pstdev(values),
                "min": min(values),
                "max": max(values),
                "n": len(values),
            }
    return out


def _run_one(scenario: str, overrides: list[str], out: str) -> dict[str, Any]:
    """One run in a worker process; the metrics that the bench keeps."""
    import sag_app  # noqa: F401  (environment before mujoco)
    from sag_app.app import RunOptions, run_scenario
    from sag_app.scenario import load_scenario

    loaded = load_scenario(scenario, overrides)
    metrics = run_scenario(loaded, RunOptions(Path(out), record=False, overrides=tuple(overrides)))
    return {k: metrics.get(k) for k in KEPT if k in metrics}


def _numbers(spec: str, value: Any) -> tuple[float, ...]:
    items = value if isinstance(value, list) else [value]
    if not items or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in items):
        raise ConfigError(f"--vary {spec!r}: LO and HI must be numbers or arrays of numbers")
    return tuple(float(v) for v in items)
