"""A pan of the camera across the front before the paper's search path (our addition, off by
default: ``mission.front_pan_deg``).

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


def pan_azimuth(w: float, rate: float, t: float) -> float:
    """Azimuth [rad] at ``t`` [s] of a pan at the constant rate ``rate`` [rad/s] from ahead to
    ``-w`` (right), across to ``+w`` (left) and back ahead: a triangle of period ``4 w / rate``.
    """
    s = min(rate * t, 4.0 * w)  # angle travelled
    if s <= w:
        return -s
    if s <= 3.0 * w:
        return s - 2.0 * w
    return 4.0 * w - s


class FrontScan(ArmLeaf):
    """Camera azimuth :func:`pan_azimuth` (right first, then left, at the constant rate
    ``scan_speed``) at the home wrist point, with ``w = front_pan_deg``: one period is ``T = 4 w
    / scan_speed``. SUCCESS after one period and a settle; at once, writing nothing, when ``w`` is
    0. A constant rate covers ``±w`` in 2/π of the time of a sine of the same peak rate.

    Off by default: in ``lost_object`` the pan sees the bottle in the hand of the person who is
    carrying it away, and the Grasp that follows, begun on a moving object, did not converge
    (measured with the ±45° constant-rate pan on: Search again at 12.04 s, the bottle seen in
    the moving hand at 15.46 s, Grasp from 17.56 s to 77.56 s without a hold, ``timeout`` at
    110 s; without the pan, held from 55.48 s). ``sag_bottle`` with it on still succeeds (held
    from 37.30 s instead of 32.68 s: the pan costs ~4.5 s when nothing is ahead). The throw
    scenarios turn it on at ±45°, the sector a thrower may stand in."""

    def update(self) -> Status:
        """Pan; SUCCESS once back at the front and settled."""
        p = self.ctx.params
        w = math.radians(p.front_pan_deg)
        if w <= 0.0:
            return Status.SUCCESS
        period = 4.0 * w / p.scan_speed
        azimuth = pan_azimuth(w, p.scan_speed, self.elapsed)
        self.look(self.ctx.circle.point(0.0), azimuth, p.front_depression_deg)
        self.stand()
        return Status.SUCCESS if self.elapsed > period + SETTLE_S else Status.RUNNING
