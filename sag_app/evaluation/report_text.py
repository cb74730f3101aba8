"""The Markdown of ``sag report``: one bench, or two side by side."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sag_app.evaluation.report_data import (
    Bench,
    fault_table,
    parameter_columns,
    success_bins,
    time_to_grasp,
)
from sag_app.evaluation.stats import SUMMARISED, moments, wilson

TTG = "time_to_grasp"
IN_VIEW = 0.9  # a flight counts as kept in view from this fraction of its frames on


def percent(x: float | None) -> str:
    """A fraction as a percentage with one decimal, or a dash."""
    return "–" if x is None else f"{100.0 * x:.1f} %"


def success_text(stats: Mapping[str, Any]) -> str:
    """``k / n = r % (95 % CI lo–hi %)``, or why there is no rate."""
    if stats.get("success_rate") is None:
        return "not scored (the task has no success criterion)"
    lo, hi = stats["success_ci95"]
    return (
        f"{stats['success']} / {stats['scored']} = {percent(stats['success_rate'])} "
        f"(95 % Wilson interval {percent(lo)} – {percent(hi)})"
    )


def report_markdown(bench: Bench, figures: Mapping[str, Path]) -> str:
    """The report of one bench; ``figures`` maps plot names to paths relative to it."""
    stats = bench.stats
    lines = [f"# Bench report: {bench.scenario}", "", f"Directory: `{bench.path}`", "",
             "| | |", "| --- | --- |", f"| runs | {stats['n']} |",
             f"| errors | {stats['errors']} ({stats['crashes']} crashed workers) |",
             f"| fell | {stats['fell']} |", f"| success | {success_text(stats)} |"]  # fmt: skip
    lines += [*_throughput(bench.throughput), ""]
    lines += _failures(stats) + _faults(bench) + _ttg(bench, figures.get(TTG)) + _flight(bench)
    lines += _parameters(bench, figures)
    return "\n".join(lines) + "\n"


def _throughput(throughput: Mapping[str, Any] | None) -> list[str]:
    """The table row of the bench's throughput, if it ran any run (not a report of a bench that
    ``bench.json`` does not yet summarise)."""
    if not throughput or throughput.get("sim_s_per_wall_s_per_core") is None:
        return []
    t = throughput
    return [f"| throughput | {t['sim_s_per_wall_s_per_core']:.2f} s of simulation per second of "
            f"wall per core ({t['runs']} runs, {t['sim_s']:.0f} s simulated in {t['wall_s']:.0f} s"
            f" on {t['cores']} cores) |"]  # fmt: skip


def _flight(bench: Bench) -> list[str]:
    """Thrown-object runs: flights kept in view, overall and where the wrist could follow.

    ``flight_within_reach`` (the run's metric, from the ground-truth ``flight_required_rate``
    and the run's ``arm.ibvs.max_rate``) says whether the wrist's rated speed can keep the object
    in view at all; runs from before that metric count only in the first line.
    """
    flights = [r for r in bench.rows if r.get("in_fov_fraction_flight") is not None]
    if not flights:
        return []
    lines = [f"## In flight (in view: ≥ {IN_VIEW:g} of the flight's frames)", "",
             "| flights | in view | 95 % interval |", "| --- | ---: | --- |"]  # fmt: skip
    reachable = [r for r in flights if r.get("flight_within_reach") is True]
    for name, group in (("all", flights), ("within the wrist's rated speed", reachable)):
        k = sum(r["in_fov_fraction_flight"] >= IN_VIEW for r in group)
        rate = wilson(k, len(group))
        lines.append(f"| {name} ({len(group)}) | {k} | {percent(rate.lo)} – {percent(rate.hi)} |")
    return [*lines, ""]


def _failures(stats: Mapping[str, Any]) -> list[str]:
    lines = ["## Failures", ""]
    failure = stats.get("failure")
    if failure is None:
        return [*lines, "The runs report no `failure` metric: success only.", ""]
    if not failure:
        return [*lines, "No failed run.", ""]
    rows = [f"| {name} | {count} |" for name, count in failure.items()]
    return [*lines, "| category | runs |", "| --- | ---: |", *rows, ""]


def _faults(bench: Bench) -> list[str]:
    """Runs and failures by the kind of fault they had (a soak's ``[random_faults]``)."""
    table = fault_table(bench.rows)
    if not table:
        return []
    lines = ["## By fault kind", "", "| fault | runs | success | fell | failures |",
             "| --- | ---: | ---: | ---: | --- |"]  # fmt: skip
    for row in table:
        failures = ", ".join(f"{name} {n}" for name, n in sorted(row.failures.items())) or "–"
        lines.append(f"| {row.kind} | {row.runs} | {row.success} | {row.fell} | {failures} |")
    return [*lines, ""]


def _ttg(bench: Bench, figure: Path | None) -> list[str]:
    lines = ["## Time to grasp (successful runs)", ""]
    values = time_to_grasp(bench)
    if not values:
        return [*lines, "No successful run with a time to grasp.", ""]
    m = moments(values)
    lines += ["| n | mean [s] | std [s] | median [s] | min [s] | max [s] |",
              "| ---: | ---: | ---: | ---: | ---: | ---: |",
              f"| {m['n']} | {m['mean']:.2f} | {m['std']:.2f} | {m['median']:.2f} | "
              f"{m['min']:.2f} | {m['max']:.2f} |", ""]  # fmt: skip
    return lines + ([f"![time-to-grasp histogram]({figure})", ""] if figure else [])


def _parameters(bench: Bench, figures: Mapping[str, Path]) -> list[str]:
    columns = parameter_columns(bench.rows)
    if not columns or bench.stats.get("success_rate") is None:
        return []
    lines = ["## Success against the varied parameters", ""]
    for name, xs in columns.items():
        lines += [f"### `{name}`", "", "| bin | runs | successes | rate | 95 % interval |",
                  "| --- | ---: | ---: | ---: | --- |"]  # fmt: skip
        for b in success_bins(xs, list(bench.rows)):
            interval = f"{percent(b.rate.lo)} – {percent(b.rate.hi)}"
            lines.append(
                f"| {b.lo:.3g} – {b.hi:.3g} | {b.rate.n} | {b.rate.k} | "
                f"{percent(b.rate.rate)} | {interval} |"
            )
        figure = figures.get(name)
        lines += ["", f"![success against {name}]({figure})", ""] if figure else [""]
    return lines


def comparison_markdown(a: Bench, b: Bench) -> str:
    """Two benches side by side: success and interval, failures, metric means."""
    sa, sb = a.stats, b.stats
    rows = [("scenario", a.scenario, b.scenario), ("runs", sa["n"], sb["n"]),
            ("errors", sa["errors"], sb["errors"]), ("fell", sa["fell"], sb["fell"]),
            ("success", success_text(sa), success_text(sb))]  # fmt: skip
    categories = sorted({*(sa.get("failure") or {}), *(sb.get("failure") or {})})
    rows += [(f"failure: {c}", _count(sa, c), _count(sb, c)) for c in categories]
    means = [(f"{key} (mean ± std)", _mean(sa, key), _mean(sb, key)) for key in SUMMARISED]
    rows += [row for row in means if row[1:] != ("–", "–")]
    lines = [f"# Bench comparison: `{a.path}` vs `{b.path}`", "",
             f"| | `{a.path.name}` | `{b.path.name}` |", "| --- | --- | --- |"]  # fmt: skip
    lines += [f"| {name} | {x} | {y} |" for name, x, y in rows]
    return "\n".join([*lines, "", _overlap(sa, sb), ""])


def _count(stats: Mapping[str, Any], category: str) -> str:
    failure = stats.get("failure")
    return "–" if failure is None else str(failure.get(category, 0))


def _mean(stats: Mapping[str, Any], key: str) -> str:
    m = stats.get(key)
    return "–" if m is None else f"{m['mean']:.4g} ± {m['std']:.2g} (n={m['n']})"


def _overlap(sa: Mapping[str, Any], sb: Mapping[str, Any]) -> str:
    if sa.get("success_ci95") is None or sb.get("success_ci95") is None:
        return "Success intervals: not both benches are scored."
    (alo, ahi), (blo, bhi) = sa["success_ci95"], sb["success_ci95"]
    overlap = alo <= bhi and blo <= ahi
    verdict = "overlap" if overlap else "do not overlap"
    return f"The two 95 % success intervals {verdict}."
