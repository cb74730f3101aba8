"""The tree's time source: simulation time, never wall time.

A clock is any zero-argument callable returning the current time in seconds. The runner passes
one bound to the simulation (``lambda: data.time``); tests use :class:`ManualClock`. Timed nodes
(:class:`~sag_app.tree.decorators.Timeout`, ``Delay``, ``Sleep``) take it at construction or from
``setup(clock=...)``.
"""

from __future__ import annotations

from collections.abc import Callable

from sag_app.errors import SagError

Clock = Callable[[], float]


class ClockError(SagError):
    """A timed node was ticked without a clock."""


class ManualClock:
    """A clock advanced by hand, e.g. by 20 ms of simulation time per tree tick.

    Args:
        t: initial time [s].
    """

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        """Current time [s]."""
        return self.t

    def set(self, t: float) -> None:
        """Jump to time ``t`` [s] (must not be earlier than now)."""
        if t < self.t:
            raise ValueError(f"time cannot go backwards ({t} s < {self.t} s)")
        self.t = t

    def advance(self, dt: float) -> None:
        """Move time forward by ``dt`` [s] (must be >= 0)."""
        if dt < 0.0:
            raise ValueError(f"time cannot go backwards (dt = {dt} s)")
        self.t += dt


class ClockUser:
    """Mixin for behaviours that measure durations on the injected clock."""

    _clock: Clock | None = None

    def bind_clock(self, clock: Clock | None) -> None:
        """Use ``clock`` from now on (ignored when None)."""
        if clock is not None:
            self._clock = clock

    def now(self) -> float:
        """Current time [s] on the injected clock.

        Raises:
            ClockError: no clock was given at construction or in ``setup(clock=...)``.
        """
        if self._clock is None:
            raise ClockError(
                f"{type(self).__name__} needs a clock: pass clock= to load_tree() or setup()"
            )
        return self._clock()
