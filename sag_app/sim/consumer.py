"""Consumers served by the sim thread at a fixed sim-time period (the behaviour tree).

* lockstep: :meth:`ConsumerPort.serve` calls the consumer on the sim thread and returns when
  it has finished, so the trajectory is deterministic whatever the machine's speed. (Handing
  the snapshot to a worker thread and waiting for it computes the same, but the two thread
  switches per call cost more wall time than the tree's tick: the tree's share of a sim tick
  went from 50-53 to 20-22 µs of wall with this, `benchmarks/bench_mission.py`, quiet machine.)
* realtime: the consumer runs on its own worker thread; :meth:`ConsumerPort.serve` drops the
  latest snapshot into a one-slot mailbox and returns at once; the consumer works on the
  newest snapshot when it is free.

An exception raised by the consumer is re-raised in the sim thread (at once in lockstep, at
the next ``serve`` in realtime), as a :class:`~sag_app.errors.SimulationError`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from sag_app.errors import SimulationError
from sag_app.robot.state import RobotState

ConsumerFn = Callable[[RobotState], None]


class ConsumerPort:
    """A periodic consumer of robot-state snapshots: inline in lockstep, else on a worker thread."""

    def __init__(self, name: str, fn: ConsumerFn, period_ticks: int, *, lockstep: bool) -> None:
        if period_ticks < 1:
            raise ValueError("period_ticks must be >= 1")
        self.name = name
        self.period_ticks = period_ticks
        self._fn = fn
        self._lockstep = lockstep
        self._cv = threading.Condition()
        self._pending: RobotState | None = None
        self._stopped = False
        self._error: BaseException | None = None
        self._thread = (
            None
            if lockstep
            else threading.Thread(target=self._work, name=f"consumer-{name}", daemon=True)
        )

    def start(self) -> None:
        """Start the worker thread (realtime; lockstep runs the consumer on the caller's)."""
        if self._thread is not None:
            self._thread.start()

    def serve(self, state: RobotState) -> None:
        """Run the consumer on a snapshot (lockstep), or hand it over (realtime)."""
        if self._lockstep:
            try:
                self._fn(state)
            except Exception as exc:
                raise self._failure(exc) from exc
            return
        with self._cv:
            self._raise_pending_error()
            self._pending = state
            self._cv.notify_all()

    def stop(self) -> None:
        """Stop the worker after its current call; re-raise its last error."""
        with self._cv:
            self._stopped = True
            self._cv.notify_all()
        if self._thread is not None and self._thread.is_alive():
            self._thread.join(timeout=10.0)
        with self._cv:
            self._raise_pending_error()

    def _raise_pending_error(self) -> None:
        if self._error is not None:
            error, self._error = self._error, None
            raise self._failure(error) from error

    def _failure(self, error: BaseException) -> SimulationError:
        return SimulationError(f"consumer '{self.name}' failed: {error}")

    def _work(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._pending is not None or self._stopped)
                if self._stopped:
                    return
                state, self._pending = self._pending, None
            try:
                assert state is not None
                self._fn(state)
            except BaseException as exc:  # noqa: BLE001 - handed to the sim thread
                with self._cv:
                    self._error = exc
