"""Run-wide metrics every scenario reports: falls and simulator health."""

from __future__ import annotations

import math

import mujoco

from sag_app.sim.loop import Handler, Simulation

FALL_HEIGHT_M = 0.25  # trunk origin below this height: fallen (standing ≈ 0.5 m)
FALL_TILT_RAD = math.radians(50.0)  # trunk z axis tilted more than this from vertical: fallen


class FallMonitor(Handler):
    """Detects a fall (trunk too low or tilted) and a diverging simulation (non-finite state)."""

    def __init__(self) -> None:
        self.fell = False
        self.fall_time_s: float | None = None
        self.diverged = False
        self.min_height_m = math.inf
        self._cos_fall_tilt = math.cos(FALL_TILT_RAD)
        self._bad_qacc = int(mujoco.mjtWarning.mjWARN_BADQACC)

    def after_step(self, sim: Simulation) -> None:
        """Check the state the controller saw this tick."""
        q = sim.state.q
        height, x, y = float(q[2]), float(q[3]), float(q[4])
        if sim.data.warning[self._bad_qacc].number > 0 or not math.isfinite(height + x + y):
            self.diverged = True
            self._fall(sim.time)
            return
        cos_tilt = 1.0 - 2.0 * (x * x + y * y)  # quaternion xyzw: tilt of the trunk z axis
        if height < self.min_height_m:
            self.min_height_m = height
        if height < FALL_HEIGHT_M or cos_tilt < self._cos_fall_tilt:
            self._fall(sim.time)

    def _fall(self, t: float) -> None:
        if not self.fell:
            self.fell = True
            self.fall_time_s = t

    def metrics(self) -> dict[str, object]:
        """``fell``, ``fall_time_s``, ``diverged``, ``min_base_height_m``."""
        return {
            "fell": self.fell,
            "fall_time_s": self.fall_time_s,
            "diverged": self.diverged,
            "min_base_height_m": None if math.isinf(self.min_height_m) else self.min_height_m,
        }
