"""The Markdown of ``sag ablation`` (``docs/ablation.md``), from the cells' ``runs.jsonl`` only.

Every figure in it is computed here from the rows the runs wrote; the sizes actually run are
stated next to the planned ones.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from typing import Any

from sag_app.evaluation.ablation import CONFIGURATIONS, DIAGNOSIS, EXPERIMENTS, Cell
from sag_app.evaluation.stats import failure_counts, finite_values, success_rate

PAPER_RECOVERY_S = 2.0  # the paper's IV-A: the bottle re-centred within about 2 s of a push
COMMAND = "sag ablation --out runs/ablation --doc docs/ablation.md"
DASH = "–"
Row = dict[str, Any]


def percent(x: float | None) -> str:
    """A fraction as a whole percentage, or a dash."""
    return DASH if x is None else f"{100.0 * x:.0f} %"


def success_cell(rows: Sequence[Row]) -> str:
    """``k/n (lo–hi %)``: successes of scored runs and the Wilson 95 % interval."""
    rate = success_rate(rows)
    if rate is None:
        return DASH
    return f"{rate.k}/{rate.n} ({percent(rate.lo)}–{percent(rate.hi)})"


def failures_cell(rows: Sequence[Row]) -> str:
    """``category ×count`` of the failed runs, or a dash."""
    counts = failure_counts(rows)
    if not counts:
        return DASH
    return ", ".join(f"{name} ×{n}" for name, n in counts.items())


def mean_cell(rows: Sequence[Row], key: str, fmt: str) -> str:
    """The mean of a scalar metric over the runs (``min–max`` appended when they differ)."""
    values = finite_values(rows, key)
    if not values:
        return DASH
    text = format(statistics.fmean(values), fmt)
    if len(values) > 1 and max(values) - min(values) > 0:
        text += f" ({format(min(values), fmt)}–{format(max(values), fmt)})"
    return text


def per_push(rows: Sequence[Row], key: str) -> list[list[float | None]]:
    """``rows[i][key]`` (a list per push) regrouped by push: one list of run values per push."""
    lists: list[list[Any]] = [r[key] for r in rows if isinstance(r.get(key), list)]
    n = max((len(v) for v in lists), default=0)
    return [[v[k] if k < len(v) else None for v in lists] for k in range(n)]


def push_cell(rows: Sequence[Row], key: str, fmt: str, none: str) -> str:
    """Per push, the median over the runs; ``none`` counts the runs without a value."""
    parts = []
    for values in per_push(rows, key):
        good = [float(v) for v in values if isinstance(v, int | float)]
        missing = len(values) - len(good)
        text = format(statistics.median(good), fmt) if good else none
        if good and missing:
            text += f" ({missing}× {none})"
        parts.append(text)
    return " / ".join(parts) if parts else DASH


def recovered(rows: Sequence[Row]) -> tuple[int, int, list[float]]:
    """Pushes re-centred, pushes in all, and the recovery times [s] of the re-centred ones."""
    values = [v for push in per_push(rows, "recovery_s") for v in push]
    times = [float(v) for v in values if isinstance(v, int | float)]
    return len(times), len(values), times


def push_labels(cell: Cell) -> str:
    """``+y / −y / +z / −z``: each push's direction, from the scenario's force vectors."""
    from sag_app.scenario import load_scenario

    labels = []
    for w in load_scenario(cell.scenario).disturbances:
        axis = max(range(3), key=lambda i: abs(w.force_n[i]))
        sign = "+" if w.force_n[axis] > 0 else "−"
        labels.append(f"{sign}{'xyz'[axis]}")
    return " / ".join(labels)


def _size(cell: Cell, rows: Sequence[Row]) -> str:
    return f"{len(rows)}/{len(cell.plan)}"


#: a table column: its header, its Markdown alignment and its cell from a configuration's rows
Column = tuple[str, str, Callable[[Sequence[Row]], str]]


def _table(cells: Sequence[Cell], columns: Sequence[Column]) -> list[str]:
    """A configuration per line: its key and title, runs done/planned, then ``columns``."""
    lines = [
        "| " + " | ".join(["configuration", "runs", *(c[0] for c in columns)]) + " |",
        "| " + " | ".join(["---", "---:", *(c[1] for c in columns)]) + " |",
    ]
    for cell in cells:
        rows = cell.rows()
        values = [f"({cell.config.key}) {cell.config.title}", _size(cell, rows)]
        lines.append("| " + " | ".join([*values, *(c[2](rows) for c in columns)]) + " |")
    return lines


def _mean(key: str, fmt: str) -> Callable[[Sequence[Row]], str]:
    return lambda rows: mean_cell(rows, key, fmt)


def servo_table(cells: Sequence[Cell]) -> list[str]:
    """The IV-A table: success, in view, feature RMS, recovery and stiffness per push."""
    labels = push_labels(cells[0]) if cells else ""
    return _table(cells, (
        ("success (95 % CI)", "---", success_cell),
        ("in view", "---:", _mean("in_fov_fraction", ".3f")),
        ("feature RMS", "---:", _mean("feature_err_rms", ".3f")),
        (f"recovery [s] ({labels})", "---",
         lambda rows: push_cell(rows, "recovery_s", ".2f", "never")),
        (f"stiffness at the push point [N/m] ({labels})", "---",
         lambda rows: push_cell(rows, "push_stiffness_n_per_m", ".0f", "no yield")),
        ("peak arm contact [N]", "---:", _mean("peak_contact_force_n", ".1f")),
    ))  # fmt: skip


def mission_table(cells: Sequence[Cell]) -> list[str]:
    """The IV-B / IV-C table: success, failures, in view, feature RMS, time to grasp, contact."""
    return _table(cells, (
        ("success (95 % CI)", "---", success_cell),
        ("failures", "---", failures_cell),
        ("in view", "---:", _mean("in_fov_fraction", ".3f")),
        ("in view in flight", "---:", _mean("in_fov_fraction_flight", ".3f")),
        ("feature RMS", "---:", _mean("feature_err_rms", ".3f")),
        ("time to grasp [s]", "---:",
         lambda rows: mean_cell([r for r in rows if r.get("success")], "time_to_grasp_s", ".1f")),
        ("peak arm contact [N]", "---:", _mean("peak_contact_force_n", ".1f")),
    ))  # fmt: skip


def identical_lines(cells: Sequence[Cell]) -> list[str]:
    """A note for configurations whose runs were bit-identical (same ``state_hash`` in every
    run): they are one configuration in that experiment (e.g. the shipped servo scenarios are
    (a) plus the feed-forward, i.e. (b))."""
    hashes = {}
    for cell in cells:
        rows = cell.rows()
        if rows and all("state_hash" in r for r in rows):
            hashes[cell.config.key] = tuple((r["run"], r["state_hash"]) for r in rows)
    notes = []
    keys = list(hashes)
    for i, a in enumerate(keys):
        for b in keys[i + 1 :]:
            if hashes[a] == hashes[b]:
                notes.append(f"({a}) and ({b}) ran bit-identical trajectories (the same "
                             f"`state_hash` in all {len(hashes[a])} runs): here they are one "
                             "configuration.")  # fmt: skip
    return [*notes, ""] if notes else []


def diagnosis_lines(cells: Sequence[Cell]) -> list[str]:
    """Configuration (a) against its one-key changes in IV-A, and which change helps most."""
    base = [c for c in cells if c.config.key == "a" and c.experiment.name == "servo_disturbance"]
    diag = [c for c in cells if c.config.diagnosis]
    if not (base and diag):
        return []
    lines = ["## Why (a) misses the paper's 2 s recovery", "",
             "`servo_disturbance` under (a), and (a) with one key changed. A push counts as "
             f"re-centred when ‖(x, y)‖ < 0.02 for good before the next push; the paper shows "
             f"re-centring within about {PAPER_RECOVERY_S:.0f} s.", "",
             *servo_table(base + diag), "", *identical_lines(base + diag)]  # fmt: skip
    summary = []
    for cell in base + diag:
        k, n, times = recovered(cell.rows())
        if n:
            mean = statistics.fmean(times) if times else float("nan")
            summary.append((cell, k, n, mean))
    if summary:
        lines.append("Pushes re-centred and their mean recovery time:")
        lines.append("")
        for cell, k, n, mean in summary:
            shown = f"{mean:.2f} s" if k else "none"
            lines.append(f"- ({cell.config.key}): {k} of {n} pushes, mean {shown}")
        lines.append("")
        best = max(summary[1:], key=lambda s: (s[1] / s[2], -s[3]), default=None)
        if best is not None:
            cell, k, n, mean = best
            within = sum(t <= PAPER_RECOVERY_S for t in recovered(cell.rows())[2])
            lines += [f"The one-key change that re-centres most pushes, fastest: "
                      f"**({cell.config.key})** — {cell.config.title}: {k} of {n} pushes, mean "
                      f"{mean:.2f} s, {within} within {PAPER_RECOVERY_S:.0f} s.", ""]  # fmt: skip
    return lines


def ablation_markdown(cells: Sequence[Cell], out_dir: str) -> str:
    """The whole document."""
    lines = ["# Ablation: the paper's laws against our additions", "",
             f"Generated by `{COMMAND}` (here from `{out_dir}`); every figure below was "
             "computed from the runs' rows (`runs.jsonl` of each cell, "
             "`OUT/<experiment>/<configuration>/`). Regenerate the document alone, from the "
             "runs already done, with `--doc-only`.", ""]  # fmt: skip
    partial = [c for c in cells if len(c.rows()) < len(c.plan)]
    if partial:
        done, planned = sum(len(c.rows()) for c in cells), sum(len(c.plan) for c in cells)
        lines += [f"**Partial run: {done} of the {planned} planned runs.** {len(partial)} of "
                  f"the {len(cells)} cells hold fewer runs than planned (the `runs` column, "
                  "done/planned); the rates below are of the runs done. The same command "
                  "resumes them and completes the plan.", ""]  # fmt: skip
    lines += ["Configurations:", ""]
    present = {cell.config.key for cell in cells}  # the configurations the cells ran
    lines += [f"- **({c.key})** {c.title}" + (f": `{' '.join(c.overrides)}`" if c.overrides
              else "") for c in CONFIGURATIONS if c.key in present]  # fmt: skip
    lines += ["", "(a) and (b) run the `_paper` scenario variants, (c) and (d) the shipped "
              "scenarios. The runs of one experiment draw the same values (seed, placement, "
              "friction, joint offsets) under every configuration.", ""]  # fmt: skip
    lines += ["Columns: success with its Wilson 95 % interval; *in view*, the fraction of "
              "camera frames with the object detected; *feature RMS*, the RMS of ‖(x, y)‖ "
              "(normalised image coordinates) over the servo frames (missions: the frames with "
              "the object in view); *recovery*, per push, from its end until ‖(x, y)‖ < 0.02 "
              "for good (median over the runs; *never*: not before the next push); "
              "*stiffness*, the push force over the pushed point's yield along it (the "
              "forearm's centre of mass in the trunk's heading frame, its mean over the last "
              "0.25 s of the push minus the 0.5 s before it); *peak arm contact*, the largest "
              "normal force of a contact between the arm or gripper (the pads' squeeze "
              "excepted) and the world. In IV-A the only interaction is the 10 N push itself. "
              "Means are over the runs, with the range in brackets.", ""]  # fmt: skip
    for exp in EXPERIMENTS:
        exp_cells = [c for c in cells if c.experiment is exp and not c.config.diagnosis]
        if not exp_cells:
            continue
        lines += [f"## {exp.section}: `{exp.name}`", "", f"{exp.what}.", ""]
        lines += mission_table(exp_cells) if exp.mission else servo_table(exp_cells)
        lines.append("")
        lines += identical_lines(exp_cells)
    lines += diagnosis_lines(cells)
    return "\n".join(lines) + "\n"


__all__ = ["CONFIGURATIONS", "DIAGNOSIS", "ablation_markdown"]
