"""Consumer ports: lockstep waits for the consumer, realtime does not; errors reach the caller."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from sag_app.errors import SimulationError
from sag_app.robot.state import RobotState
from sag_app.sim.consumer import ConsumerPort


def _state(t: float) -> RobotState:
    return RobotState(t, np.zeros(7), np.zeros(6), np.zeros(0), np.zeros(4, dtype=bool))


def test_lockstep_serve_waits_until_the_consumer_is_done() -> None:
    seen: list[float] = []

    def slow(state: RobotState) -> None:
        time.sleep(0.01)
        seen.append(state.t)

    port = ConsumerPort("slow", slow, 20, lockstep=True)
    port.start()
    for k in range(5):
        port.serve(_state(0.02 * k))
        assert seen == [0.02 * i for i in range(k + 1)]  # done before serve returned
    port.stop()


def test_realtime_serve_returns_at_once_and_keeps_only_the_latest() -> None:
    gate = threading.Event()
    seen: list[float] = []

    def blocked(state: RobotState) -> None:
        gate.wait(timeout=5.0)
        seen.append(state.t)

    port = ConsumerPort("rt", blocked, 20, lockstep=False)
    port.start()
    start = time.perf_counter()
    for k in range(10):
        port.serve(_state(float(k)))
    assert time.perf_counter() - start < 1.0  # never waited for the blocked consumer
    gate.set()
    deadline = time.perf_counter() + 5.0
    while 9.0 not in seen and time.perf_counter() < deadline:
        time.sleep(0.001)
    port.stop()
    assert seen[-1] == 9.0  # the newest snapshot is always served
    assert len(seen) <= 2  # the ones in between were superseded, not queued


def test_consumer_error_is_raised_in_the_sim_thread() -> None:
    def broken(state: RobotState) -> None:
        raise RuntimeError(f"boom at {state.t}")

    port = ConsumerPort("broken", broken, 1, lockstep=True)
    port.start()
    with pytest.raises(SimulationError, match="consumer 'broken' failed: boom at 0.5") as info:
        port.serve(_state(0.5))
    assert isinstance(info.value.__cause__, RuntimeError)
    port.stop()


def test_lockstep_runs_the_consumer_on_the_serving_thread() -> None:
    threads: list[int] = []
    port = ConsumerPort("inline", lambda _: threads.append(threading.get_ident()), 1, lockstep=True)
    port.start()
    port.serve(_state(0.0))
    port.stop()
    assert threads == [threading.get_ident()]  # no hand-off to a worker thread
