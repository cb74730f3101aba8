"""The data of ``sag report``: a bench directory's rows and statistics, binned by parameter.

The Markdown report and the comparison of two directories (``sag report DIR [DIR2]``) are
:mod:`sag_app.evaluation.report`. The rows are read from ``runs.jsonl`` (so an interrupted bench
can be reported) or else from ``bench.json``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sag_app.errors import ConfigError
from sag_app.evaluation.resume import ROWS, read_rows
from sag_app.evaluation.stats import Rate, finite_values, summarise, wilson

MAX_BINS = 8


@dataclass(frozen=True)
class Bench:
    """A bench directory's rows (by run index) and statistics."""

    path: Path
    scenario: str
    rows: tuple[dict[str, Any], ...]
    stats: dict[str, Any]
    throughput: dict[str, Any] | None = None


@dataclass(frozen=True)
class Bin:
    """The runs whose parameter lies in [lo, hi] and their success."""

    lo: float
    hi: float
    rate: Rate


def load_bench(path: Path) -> Bench:
    """Read a bench directory.

    Raises:
        ConfigError: neither ``runs.jsonl`` nor ``bench.json`` is there, or no run is.
    """
    rows = read_rows(path / ROWS)
    summary_path = path / "bench.json"
    scenario, throughput = None, None
    if summary_path.exists():
        summary = json.loads(summary_path.read_text())
        scenario, throughput = summary.get("scenario"), summary.get("throughput")
        rows = rows or list(summary.get("runs", []))
    if not rows:
        raise ConfigError(f"{path}: no runs (expected {ROWS} or bench.json from 'sag bench')")
    if scenario is None and (path / "plan.json").exists():
        scenario = json.loads((path / "plan.json").read_text()).get("scenario")
    ordered = tuple(sorted(rows, key=lambda r: int(r["run"])))
    return Bench(path, str(scenario or path.name), ordered, summarise(ordered), throughput)


def parameter_columns(rows: Sequence[dict[str, Any]]) -> dict[str, list[float | None]]:
    """Every sampled number that varies as a column (arrays element-wise, ``KEY[i]``).

    A column has one entry per row (None where the row lacks it); constant columns are left out.
    """
    names: list[str] = []
    for row in rows:
        for key, value in row.get("values", {}).items():
            items = [f"{key}[{i}]" for i in range(len(value))] if isinstance(value, list) else [key]
            names += [n for n in items if n not in names]
    columns = {name: [_column_value(row, name) for row in rows] for name in names}
    return {name: xs for name, xs in columns.items() if len({x for x in xs if x is not None}) > 1}


def _column_value(row: dict[str, Any], name: str) -> float | None:
    values = row.get("values", {})
    if name in values:
        return float(values[name])
    key, _, index = name.rpartition("[")
    array = values.get(key)
    return float(array[int(index[:-1])]) if isinstance(array, list) else None


def success_bins(xs: Sequence[float | None], rows: Sequence[dict[str, Any]]) -> list[Bin]:
    """Scored runs binned on equal widths of ``xs`` (about sqrt(n) bins, at most 8)."""
    pairs = [(x, r) for x, r in zip(xs, rows, strict=True) if x is not None and _scored(r)]
    if not pairs:
        return []
    lo, hi = min(x for x, _ in pairs), max(x for x, _ in pairs)
    count = 1 if hi == lo else max(1, min(MAX_BINS, round(math.sqrt(len(pairs)))))
    width = (hi - lo) / count
    bins = []
    for i in range(count):
        b_lo, b_hi = lo + i * width, hi if i == count - 1 else lo + (i + 1) * width
        inside = [r for x, r in pairs if b_lo <= x <= b_hi and (x < b_hi or i == count - 1)]
        k = sum(1 for r in inside if r.get("success") is True)
        bins.append(Bin(b_lo, b_hi, wilson(k, len(inside))))
    return bins


def _scored(row: dict[str, Any]) -> bool:
    """A row that counts in the success rate (see :mod:`sag_app.evaluation.stats`)."""
    if "error" in row:
        return row.get("error_kind") == "simulation"
    return row.get("success") is not None


def time_to_grasp(bench: Bench) -> list[float]:
    """The time to grasp of the successful runs [s]."""
    return finite_values([r for r in bench.rows if r.get("success") is True], "time_to_grasp_s")


@dataclass(frozen=True)
class FaultRow:
    """The runs that had a fault of one kind: how many, succeeded, fell, and their failures."""

    kind: str
    runs: int
    success: int
    fell: int
    failures: dict[str, int]


def fault_table(rows: Sequence[dict[str, Any]]) -> list[FaultRow]:
    """One row per fault kind among the runs' ``faults`` (a run with two kinds counts in both;
    a run with two faults of one kind once); empty when no run had a fault."""
    kinds: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        for kind in sorted({f["kind"] for f in row.get("faults") or ()}):
            kinds.setdefault(kind, []).append(row)
    table = []
    for kind, runs in sorted(kinds.items()):
        failures: dict[str, int] = {}
        for r in runs:
            if r.get("success") is not True:
                category = "error" if "error" in r else str(r.get("failure") or "unknown")
                failures[category] = failures.get(category, 0) + 1
        success = sum(1 for r in runs if r.get("success") is True)
        fell = sum(1 for r in runs if r.get("fell") is True)
        table.append(FaultRow(kind, len(runs), success, fell, failures))
    return table
