"""``sag bench``: Monte-Carlo runs of one scenario over seeds and sampled parameters.

Run ``i`` gets ``seed = seed0 + i`` and, for every variation, values drawn from a generator
seeded by ``seed0``: the same command plans the same runs. A :class:`Variation` (``--vary
KEY=LO:HI``) draws a key uniformly in [LO, HI] (numbers, or arrays element-wise); a
:class:`PolarVariation` (a sweep file's ``[polar]``) draws a distance and a bearing around a
centre and sets an ``[x, y]`` key. Every planned scenario is validated before the first run
starts.

Outputs in ``OUT/``: ``plan.json`` (the plan, written first), ``runs.jsonl`` (one row per
finished run, appended as each run finishes, in completion order; a row holds the overrides,
the sampled ``values`` as numbers, the kept metrics, or an ``error``), ``run_NNN/`` (each run's
``metrics.json`` and ``replay.json``, for ``sag replay``) and ``bench.json`` (the final summary:
plan, rows by run index, statistics with ``success_ci95``, and the ``throughput`` of the runs
this invocation ran: their simulated seconds per second of wall per core used). ``--resume``
keeps the rows of a previous bench of the same plan and runs only the others.
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from sag_app.config import parse_value
from sag_app.errors import ConfigError
from sag_app.evaluation.executors import ExecutorKind, Task, execute
from sag_app.evaluation.resume import done_rows, write_plan
from sag_app.evaluation.stats import summarise

log = logging.getLogger(__name__)

Values = dict[str, float | list[float]]


class Sampler(Protocol):
    """Something that draws one run's override(s) and numeric values."""

    def sample(self, rng: np.random.Generator) -> tuple[str | tuple[str, ...], Values]:
        """One ``key=value`` override (or several drawn together) and the values it sets
        (named columns)."""
        ...


def _rounded(values: np.ndarray) -> list[float]:
    """Values as the override text writes them (6 significant digits), so columns match it."""
    return [float(f"{v:.6g}") for v in values]


def _override(key: str, values: Sequence[float], is_array: bool) -> str:
    text = ", ".join(f"{v:.6g}" for v in values)
    return f"{key}=[{text}]" if is_array else f"{key}={text}"


@dataclass(frozen=True)
class Variation:
    """A scenario key drawn uniformly in [lo, hi] (scalars, or arrays element-wise)."""

    key: str
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    is_array: bool

    def sample(self, rng: np.random.Generator) -> tuple[str, Values]:
        """One ``key=value`` override and its value (a number or a list)."""
        values = _rounded(rng.uniform(np.array(self.lo), np.array(self.hi)))
        column = values if self.is_array else values[0]
        return _override(self.key, values, self.is_array), {self.key: column}


@dataclass(frozen=True)
class PolarVariation:
    """An ``[x, y]`` key at a distance and bearing from a centre, both drawn uniformly.

    The distance is uniform in [r_lo, r_hi] (not uniform in area: every distance band gets as
    many runs), the bearing [rad] in [b_lo, b_hi] from the world x axis. The run's values hold
    ``KEY`` [m] = [x, y], ``KEY:radius`` [m] and ``KEY:bearing`` [rad].
    """

    key: str
    centre: tuple[float, float]
    radius: tuple[float, float]
    bearing: tuple[float, float]

    def __post_init__(self) -> None:
        if not 0.0 <= self.radius[0] <= self.radius[1]:
            raise ConfigError(f"polar {self.key}: radius must be 0 <= LO <= HI, got {self.radius}")
        if self.bearing[0] > self.bearing[1]:
            raise ConfigError(f"polar {self.key}: bearing LO must not exceed HI")

    def sample(self, rng: np.random.Generator) -> tuple[str, Values]:
        """One ``key=[x, y]`` override, with the distance and bearing drawn."""
        lo, hi = (self.radius[0], self.bearing[0]), (self.radius[1], self.bearing[1])
        r, b = _rounded(rng.uniform(lo, hi))
        xy = _rounded(np.array(self.centre) + r * np.array([math.cos(b), math.sin(b)]))
        values: Values = {self.key: xy, f"{self.key}:radius": r, f"{self.key}:bearing": b}
        return _override(self.key, xy, True), values


@dataclass(frozen=True)
class PlannedRun:
    """One run of the plan: its index, seed, overrides (fixed, seed, sampled) and values."""

    index: int
    seed: int
    overrides: tuple[str, ...]
    values: Mapping[str, float | list[float]]

    def record(self) -> dict[str, Any]:
        """The run as a JSON row (``plan.json``, and the head of its ``runs.jsonl`` row)."""
        return {"run": self.index, "seed": self.seed, "overrides": list(self.overrides),
                "values": dict(self.values)}  # fmt: skip


def parse_variation(spec: str) -> Variation:
    """Parse ``KEY=LO:HI``, e.g. ``world.robot_yaw=-0.5:0.5`` or ``world.stool.pos=[1,0]:[2,1]``.

    Raises:
        ConfigError: not of that form, not numbers, shapes differ, or LO > HI.
    """
    key, sep, rest = spec.partition("=")
    lo_text, sep2, hi_text = rest.partition(":")
    if not (sep and sep2 and key.strip()):
        raise ConfigError(f"--vary {spec!r}: expected KEY=LO:HI")
    lo = parse_value(spec, lo_text, "--vary")
    hi = parse_value(spec, hi_text, "--vary")
    return make_variation(key.strip(), lo, hi, f"--vary {spec!r}")


def make_variation(key: str, lo: Any, hi: Any, where: str) -> Variation:
    """A variation from parsed bounds; ``where`` names the source in errors."""
    lo_t, hi_t = _numbers(where, lo), _numbers(where, hi)
    if len(lo_t) != len(hi_t) or isinstance(lo, list) != isinstance(hi, list):
        raise ConfigError(f"{where}: LO and HI must have the same shape")
    if any(a > b for a, b in zip(lo_t, hi_t, strict=True)):
        raise ConfigError(f"{where}: LO must not exceed HI")
    return Variation(key, lo_t, hi_t, isinstance(lo, list))


def plan_runs(
    runs: int, seed0: int, samplers: Sequence[Sampler], overrides: Sequence[str]
) -> list[PlannedRun]:
    """Every run's overrides (fixed overrides first, then seed and sampled values)."""
    if runs < 1:
        raise ConfigError(f"--runs must be >= 1, got {runs}")
    rng = np.random.default_rng(seed0)
    plan = []
    for i in range(runs):
        drawn = [s.sample(rng) for s in samplers]
        values: Values = {k: v for _, vals in drawn for k, v in vals.items()}
        sampled = tuple(
            t for text, _ in drawn for t in ((text,) if isinstance(text, str) else text)
        )
        plan.append(PlannedRun(i, seed0 + i, (*overrides, f"seed={seed0 + i}", *sampled), values))
    return plan


def run_bench(
    scenario: str,
    plan: Sequence[PlannedRun],
    out_dir: Path,
    jobs: int,
    *,
    executor: ExecutorKind = ExecutorKind.POOL,
    address: str | None = None,
    resume: bool = False,
    report: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Validate every planned run, run those not done, stream rows, write ``bench.json``."""
    from sag_app.app import write_json
    from sag_app.scenario import load_scenario

    for run in plan:
        load_scenario(scenario, run.overrides)  # raises ConfigError before anything runs
    records = [run.record() for run in plan]
    rows = done_rows(out_dir, scenario, records) if resume else {}
    todo = [_task(scenario, run, out_dir) for run in plan if run.index not in rows]
    results = execute(executor, todo, jobs, address)  # checks the executor, runs nothing yet
    out_dir.mkdir(parents=True, exist_ok=True)
    write_plan(out_dir, scenario, records, kept=list(rows.values()))
    log.info("%d runs to do, %d done before", len(todo), len(rows))
    started, ran = time.perf_counter(), []
    with (out_dir / "runs.jsonl").open("a") as stream:
        for index, outcome in results:
            rows[index] = {**records[index], **outcome}
            ran.append(rows[index])
            stream.write(json.dumps(rows[index]) + "\n")
            stream.flush()
            if report is not None:
                report(rows[index])
    ordered = [rows[i] for i in sorted(rows)]
    summary = {"scenario": scenario, "runs": ordered, "stats": summarise(ordered)}
    summary["throughput"] = throughput(ran, time.perf_counter() - started, jobs, executor)
    write_json(out_dir / "bench.json", summary)
    return summary


def throughput(
    rows: Sequence[Mapping[str, Any]], wall_s: float, jobs: int, executor: ExecutorKind
) -> dict[str, Any]:
    """Simulated seconds per second of wall per core of the runs in ``rows``, which took
    ``wall_s`` with ``jobs`` parallel runs: cores used = ``jobs``, at most the machine's cores
    for the local pool (a Ray cluster's are its own)."""
    sim_s = sum(float(r.get("sim_time_s") or 0.0) for r in rows)
    cores = jobs if executor is not ExecutorKind.POOL else min(jobs, os.cpu_count() or 1)
    per_core = sim_s / (wall_s * cores) if wall_s > 0.0 and cores > 0 else None
    return {"runs": len(rows), "sim_s": round(sim_s, 3), "wall_s": round(wall_s, 3),
            "cores": cores, "sim_s_per_wall_s_per_core": per_core}  # fmt: skip


def _task(scenario: str, run: PlannedRun, out_dir: Path) -> Task:
    return Task(
        run.index, scenario, run.overrides, str((out_dir / f"run_{run.index:03d}").resolve())
    )


def _numbers(where: str, value: Any) -> tuple[float, ...]:
    items = value if isinstance(value, list) else [value]
    if not items or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in items):
        raise ConfigError(f"{where}: LO and HI must be numbers or arrays of numbers")
    return tuple(float(v) for v in items)
