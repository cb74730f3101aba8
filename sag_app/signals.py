"""Stop signals (SIGINT, SIGTERM) routed to a handler for the length of a block."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterable, Iterator
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

Handler = Callable[[int, FrameType | None], None]


@contextlib.contextmanager
def handled(signals: Iterable[int], handler: Handler) -> Iterator[None]:
    """Route ``signals`` to ``handler`` inside the block, then restore the previous handlers.

    Python delivers signals to the main thread only, so elsewhere this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, handler) for s in signals}
    try:
        yield
    finally:
        for sig, old in previous.items():
            if old is not None:  # None: a handler set from C, which Python cannot restore
                signal.signal(sig, old)
