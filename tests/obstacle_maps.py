"""Obstacle maps for the tests: occupied rectangles painted into a fresh map."""

from __future__ import annotations

from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.params import ObstacleParams


def map_with_boxes(
    *boxes: tuple[float, float, float, float], params: ObstacleParams | None = None
) -> ObstacleMap:
    """A map whose occupied cells are the rectangles ``(x0, x1, y0, y1)`` [m] (a table's top,
    a chair, a post), each cell whose lower corner lies within one (``params``: the map's,
    the defaults if None)."""
    m = ObstacleMap(params or ObstacleParams())
    p = m.params
    for x0, x1, y0, y1 in boxes:
        c0, c1 = (int((v + p.extent_m) / p.cell_m) for v in (x0, x1 - 1e-9))
        r0, r1 = (int((v + p.extent_m) / p.cell_m) for v in (y0, y1 - 1e-9))
        m.evidence[r0 : r1 + 1, c0 : c1 + 1] = p.max_evidence
    return m
