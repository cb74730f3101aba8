"""Small time-series plots as PNG, drawn with OpenCV (no plotting library needed)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import cv2
import numpy as np

COLOURS = [(200, 60, 30), (30, 140, 40), (40, 40, 200), (150, 0, 150)]  # BGR
W, H, MARGIN = 900, 360, 50


def write_plot(
    path: Path,
    t: np.ndarray,
    series: Mapping[str, np.ndarray],
    title: str,
    shade: Sequence[tuple[float, float]] = (),
) -> None:
    """Plot ``series`` against ``t`` [s] into ``path``; ``shade`` marks time windows (pushes)."""
    img = np.full((H, W, 3), 255, np.uint8)
    values = np.concatenate([np.asarray(v, float) for v in series.values()])
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    if hi - lo < 1e-9:
        lo, hi = lo - 1.0, hi + 1.0
    t0, t1 = float(t[0]), float(max(t[-1], t[0] + 1e-6))

    def px(tt: np.ndarray, vv: np.ndarray) -> np.ndarray:
        x = MARGIN + (tt - t0) / (t1 - t0) * (W - 2 * MARGIN)
        y = H - MARGIN - (vv - lo) / (hi - lo) * (H - 2 * MARGIN)
        return np.stack([x, y], axis=1).astype(np.int32)

    for a, b in shade:
        (xa, _), (xb, _) = px(np.array([a, b]), np.array([lo, lo]))
        cv2.rectangle(img, (int(xa), MARGIN), (int(xb), H - MARGIN), (225, 225, 225), -1)
    cv2.rectangle(img, (MARGIN, MARGIN), (W - MARGIN, H - MARGIN), (0, 0, 0), 1)
    if lo < 0.0 < hi:
        zero = px(np.array([t0, t1]), np.zeros(2))
        cv2.line(img, tuple(zero[0]), tuple(zero[1]), (160, 160, 160), 1)
    for k, (name, v) in enumerate(series.items()):
        ok = np.isfinite(np.asarray(v, float))
        colour = COLOURS[k % len(COLOURS)]
        for run in np.split(np.arange(len(t)), np.flatnonzero(np.diff(ok.astype(int)) != 0) + 1):
            run = run[ok[run]]
            if run.size > 1:
                cv2.polylines(img, [px(t[run], np.asarray(v)[run])], False, colour, 1, cv2.LINE_AA)
        cv2.putText(img, name, (W - MARGIN - 60, MARGIN + 20 + 18 * k), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5, colour, 1, cv2.LINE_AA)  # fmt: skip
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(img, title, (MARGIN, 30), font, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"{hi:.3g}", (2, MARGIN + 5), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"{lo:.3g}", (2, H - MARGIN), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"{t0:.0f} s", (MARGIN, H - 20), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"{t1:.0f} s", (W - MARGIN - 30, H - 20), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), img)
