"""A pan of the camera across the front before the paper's search path (our addition).

The paper's Search (Sec. III-A) starts with the wrist arc from the front to A, on the left, and
reaches the right side only on the way to B, after the backward scan at A: an object ahead on
the right (a person holding the bottle before a throw) is seen some ten seconds late. The pan
looks right, then left, from the home wrist point and ``front_depression_deg`` below the horizon
(10°: from 1.2 m out, a hand at shoulder height up to 5 m away and a low seat are in view), so
that anything within about ±(half width + half the camera's field of view) of the heading is
seen in the first seconds.
"""

from __future__ import annotations

import math

from py_trees.common import Status

from sag_app.mission.search import SETTLE_S, ArmLeaf


class FrontScan(ArmLeaf):
    """Camera azimuth ``−w sin(2π t / T)`` (right first) at the home wrist point; the peak
    angular rate is ``scan_speed``, so ``T = 2π w / scan_speed``. SUCCESS after one period."""

    def __init__(self, name: str, half_width_deg: float) -> None:
        super().__init__(name)
        self.half_width = math.radians(half_width_deg)

    def update(self) -> Status:
        """Pan; SUCCESS once back at the front and settled."""
        p, w = self.ctx.params, self.half_width
        period = 2.0 * math.pi * w / p.scan_speed
        phase = min(1.0, self.elapsed / period) if period > 0.0 else 1.0
        azimuth = -w * math.sin(2.0 * math.pi * phase)
        self.look(self.ctx.circle.point(0.0), azimuth, p.front_depression_deg)
        self.stand()
        return Status.SUCCESS if self.elapsed > period + SETTLE_S else Status.RUNNING
