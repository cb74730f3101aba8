"""Each scheduled fault's start and end in the recording: a ``faults/log`` text entry.

The windows are the scenario's (``[t_start_s, t_end_s)``), noticed on the sim thread at the
first tick inside and after them; the entries are written by the recorder's writer
(:class:`FaultSink`), like every other logger's.
"""

from __future__ import annotations

import rerun as rr

from sag_app.sim.faults import FaultInjector
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.record_writer import TIMELINE, Sink
from sag_app.sim.recorder import RerunRecorder

FAULT_LOG = "faults/log"


class FaultLog(Handler):
    """Logs ``"<kind> [<joint>] starts"`` / ``"... ends"`` once per fault, at the tick it does."""

    def __init__(self, recorder: RerunRecorder, faults: FaultInjector) -> None:
        self.writer = recorder.writer
        self._out = self.writer.sink(FaultSink())
        self._faults = faults.faults
        self._state = [0] * len(self._faults)  # 0 before, 1 during, 2 after the window

    def after_step(self, sim: Simulation) -> None:
        """Hand over the starts and ends of this tick."""
        t = sim.time
        for i, fault in enumerate(self._faults):
            now = 1 if fault.active(t) else (2 if t >= fault.spec.t_end_s - 1e-9 else 0)
            if now <= self._state[i]:
                continue
            spec = fault.spec
            what = spec.kind.value + (f" {spec.joint}" if spec.joint else "")
            if self._state[i] == 0 and now == 2:  # a window shorter than a tick
                self.writer.submit(self._out.write, t, f"{what} starts")
            self._state[i] = now
            self.writer.submit(self._out.write, t, f"{what} {'starts' if now == 1 else 'ends'}")


class FaultSink(Sink):
    """The fault log's writer side."""

    def write(self, t: float, text: str) -> None:
        """A ``faults/log`` entry at ``t`` [s]."""
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log(FAULT_LOG, rr.TextLog(text, level=rr.TextLogLevel.WARN))
