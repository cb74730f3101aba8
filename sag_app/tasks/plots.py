"""The paper's figures as PNG with matplotlib (optional extra ``plots``).

* :func:`write_plot`: a time series (Fig. 3 features, Fig. 4 wrist velocities), push windows
  shaded;
* :func:`write_mission_figure`: a mission's top view (base path, search circle with A and B,
  object, grasp point) above its phase timeline.

Without matplotlib the figures are skipped with a warning that says how to install it; a run
never fails for a missing plot.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
DPI = 100
SERIES_SIZE_IN = (9.0, 3.6)  # → 900 x 360 px
MISSION_SIZE_IN = (8.0, 9.0)  # → 800 x 900 px
PHASE_COLOURS = {
    "Search": "#f0c419",
    "Approach": "#3b82c4",
    "Grasp": "#2e9e4f",
    "Finish": "#999",
    "SafeStop": "#d62728",
}
MISSING = (
    "plots skipped: matplotlib, a dependency of sag-app, is missing from this environment "
    "(reinstall with pip install -e .)"
)


def pyplot(*, warn: bool = True) -> Any | None:
    """matplotlib's pyplot on the Agg backend (no display), or None when missing (warned)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        if warn:
            log.warning(MISSING)
        return None
    return plt


def _split_title(title: str) -> tuple[str, str]:
    """``"wrist point velocity in H [m/s]"`` → (title, y label with the unit)."""
    if "[" in title and title.endswith("]"):
        cut = title.rindex("[")
        return title[:cut].strip(), title[cut:]
    return title, "[-]"


def write_plot(
    path: Path,
    t: np.ndarray,
    series: Mapping[str, np.ndarray],
    title: str,
    shade: Sequence[tuple[float, float]] = (),
) -> bool:
    """Plot ``series`` against ``t`` [s] into ``path``; ``shade`` marks time windows (pushes).

    Returns:
        Whether the figure was written (False without matplotlib).
    """
    plt = pyplot()
    if plt is None:
        return False
    fig, ax = plt.subplots(figsize=SERIES_SIZE_IN, dpi=DPI)
    for k, (a, b) in enumerate(shade):
        ax.axvspan(a, b, color="0.85", label="push" if k == 0 else None)
    for name, values in series.items():
        ax.plot(t, np.asarray(values, dtype=float), lw=1.2, label=name)
    ax.axhline(0.0, color="0.5", lw=0.6)
    heading, unit = _split_title(title)
    ax.set(title=heading, xlabel="time [s]", ylabel=unit, xlim=(float(t[0]), float(t[-1])))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    save_figure(fig, path)
    return True


@dataclass(frozen=True)
class MissionFigure:
    """What the mission top view shows (world frame, metres).

    Attributes:
        base_xy: base path (N, 2) [m].
        circle_xy: the search circle's allowed arc from B to A at the search's start (M, 2) [m].
        object_xy: the final object estimate (2,) [m], or None if never seen.
        grasp_xy: the end-effector where the grasp closed (2,) [m], or None.
        phases: ``[{name, t_start, t_end}, ...]`` as in metrics.json.
        t_end: the run's end [s] (closes an open phase).
        obstacles_xy: the obstacle map's occupied cells at the end (K, 2) [m], or None.
        routes_xy: the Approach's planned routes, each (L, 2) [m], as first planned.
    """

    base_xy: FloatArray
    circle_xy: FloatArray | None
    object_xy: FloatArray | None
    grasp_xy: FloatArray | None
    phases: list[dict[str, object]]
    t_end: float
    obstacles_xy: FloatArray | None = None
    routes_xy: tuple[FloatArray, ...] = ()


def write_mission_figure(path: Path, fig_data: MissionFigure) -> bool:
    """The top view above the phase timeline into ``path`` (False without matplotlib)."""
    plt = pyplot()
    if plt is None:
        return False
    fig, (top, timeline) = plt.subplots(
        2, 1, figsize=MISSION_SIZE_IN, dpi=DPI, gridspec_kw={"height_ratios": [5, 1]}
    )
    _top_view(top, fig_data)
    _timeline(timeline, fig_data.phases, fig_data.t_end)
    save_figure(fig, path)
    return True


def _top_view(ax: Any, d: MissionFigure) -> None:
    if d.obstacles_xy is not None and len(d.obstacles_xy):
        ax.plot(d.obstacles_xy[:, 0], d.obstacles_xy[:, 1], "s", color="#8c6d46", ms=2.5,
                alpha=0.7, label="obstacle map (sensed)")  # fmt: skip
    for k, route in enumerate(d.routes_xy):
        ax.plot(route[:, 0], route[:, 1], "--", color="#17becf", lw=1.2,
                label="planned route" if k == 0 else None)  # fmt: skip
    if len(d.base_xy):
        ax.plot(d.base_xy[:, 0], d.base_xy[:, 1], color="#3b82c4", lw=1.5, label="base path")
        ax.plot(*d.base_xy[0], "o", color="#3b82c4", label="start")
    if d.circle_xy is not None and len(d.circle_xy):
        ax.plot(d.circle_xy[:, 0], d.circle_xy[:, 1], color="#f0a000", lw=1.5,
                label="search circle (wrist)")  # fmt: skip
        ax.annotate("A", d.circle_xy[-1], textcoords="offset points", xytext=(4, 4))
        ax.annotate("B", d.circle_xy[0], textcoords="offset points", xytext=(4, -12))
    if d.object_xy is not None:
        ax.plot(*d.object_xy, "s", color="#d62728", ms=9, label="object estimate")
    if d.grasp_xy is not None:
        ax.plot(*d.grasp_xy, "x", color="#2e9e4f", ms=11, mew=2.5, label="grasp point")
    ax.set(title="top view", xlabel="x [m]", ylabel="y [m]", aspect="equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def _timeline(ax: Any, phases: list[dict[str, object]], t_end: float) -> None:
    for entry in phases:
        name = str(entry["name"])
        t0 = float(entry["t_start"])  # type: ignore[arg-type]
        t1 = float(entry["t_end"]) if entry["t_end"] is not None else t_end  # type: ignore[arg-type]
        ax.broken_barh([(t0, t1 - t0)], (0, 1), color=PHASE_COLOURS.get(name, "#bbb"))
        ax.text((t0 + t1) / 2, 0.5, name, ha="center", va="center", fontsize="small")
    ax.set(title="phases", xlabel="time [s]", yticks=[], xlim=(0.0, max(t_end, 1e-3)))


def save_figure(fig: Any, path: Path, dpi: int = DPI) -> Path:
    """Lay ``fig`` out, write it to ``path`` (parents made) and free it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
