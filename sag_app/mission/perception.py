"""What the mission knows about the object: the last good detection, in the world."""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from sag_app.vision.detector import Detection, DetectionStatus

FloatArray = NDArray[np.float64]

#: a detection this near a rejected place is the rejected thing again [m]
REJECT_RADIUS_M = 0.15
#: the estimates of the last this long are kept for :meth:`ObjectTracker.moved` [s]
HISTORY_S = 1.0


class ObjectTracker:
    """Keeps the object's last seen world position and time, from the detections.

    A detection that is not OK (out of view, occluded, too small, too close) leaves the last
    estimate in place; :meth:`seen_within` tells the tree how fresh it is. Positions are
    low-pass filtered (``smoothing`` = weight of the newest sample) against depth noise. Feeding
    the same detection twice (or an older one) has no effect: callers pass the latest each tick.

    Attributes:
        p_w: last estimated object position in the world [m] (3,), or None if never seen.
        last_seen_t: sim time of the last OK detection [s].
        latest: the newest detection folded in, OK or not (a blob too close to locate still
            tells :mod:`~sag_app.mission.held` that the object is between the fingers).
        low_z: the object's lower edge's height in the world [m] (``Detection.z_low_w``,
            filtered as the position is, from the detections clear of the image border: a
            clipped blob's edge is the border's), or None if never measured.
        rejected: what the grasp's check refused, oldest first (:meth:`reject`): ``(t, the
            kind it measured, the place in the world [m] (3,))``; detections within
            :data:`REJECT_RADIUS_M` of a place are ignored (``refused_objects`` in
            metrics.json).
    """

    def __init__(self, smoothing: float = 0.5) -> None:
        if not 0.0 < smoothing <= 1.0:
            raise ValueError("smoothing must be in (0, 1]")
        self.smoothing = smoothing
        self.p_w: FloatArray | None = None
        self.last_seen_t = -np.inf
        self.latest: Detection | None = None
        self.low_z: float | None = None
        self.rejected: list[tuple[float, str, FloatArray]] = []
        self._history: deque[tuple[float, FloatArray]] = deque()

    def reject(self, t: float, kind: str, p_w: FloatArray) -> None:
        """What was tracked at ``p_w`` is not the target (at ``t``, a ``kind``): forget it,
        and ignore it from now."""
        self.rejected.append((t, kind, np.asarray(p_w, dtype=np.float64).copy()))
        self.p_w, self.last_seen_t, self.low_z = None, -np.inf, None
        self._history.clear()

    def _is_rejected(self, p: FloatArray) -> bool:
        return any(float(np.linalg.norm(p - r)) < REJECT_RADIUS_M for _, _, r in self.rejected)

    def update(self, detection: Detection) -> None:
        """Fold in one detection (ignored unless newer than the last one)."""
        if self.latest is not None and detection.t <= self.latest.t:
            return
        self.latest = detection
        if detection.status is not DetectionStatus.OK or not np.isfinite(detection.p_w).all():
            return
        p = np.asarray(detection.p_w, dtype=np.float64)
        if self.rejected and self._is_rejected(p):
            return
        a = self.smoothing
        self.p_w = p.copy() if self.p_w is None else (1.0 - a) * self.p_w + a * p
        self.last_seen_t = detection.t
        self._history.append((detection.t, self.p_w.copy()))
        while self._history and self._history[0][0] < detection.t - HISTORY_S:
            self._history.popleft()
        low = detection.z_low_w
        if not detection.touches_border and np.isfinite(low):
            self.low_z = low if self.low_z is None else (1.0 - a) * self.low_z + a * low

    def moved(self, t: float, window_s: float, distance_m: float) -> bool:
        """Whether the estimate has moved more than ``distance_m`` [m] from where it was at
        any time in the last ``window_s`` seconds (at most :data:`HISTORY_S`) before ``t``."""
        if self.p_w is None:
            return False
        return any(
            t_k >= t - window_s and float(np.linalg.norm(self.p_w - p_k)) > distance_m
            for t_k, p_k in self._history
        )

    def seen_within(self, t: float, max_age_s: float) -> bool:
        """Whether an OK detection happened in the last ``max_age_s`` seconds."""
        return self.p_w is not None and t - self.last_seen_t <= max_age_s
