"""Progress of a run on the terminal: a tqdm bar (total, %, ETA, phase) or plain lines.

tqdm is maintained, small, and draws a bar only on a terminal; when stderr is not a TTY (CI,
a pipe), one plain line is written every :data:`PLAIN_PERIOD_S` of wall time instead.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import IO, Any

from sag_app.sim.loop import Handler
from sag_app.tasks.base import TaskContext, TaskParts

PLAIN_PERIOD_S = 10.0  # wall time between plain lines [s]
PhaseFn = Callable[[], str | None]


class Progress:
    """A ``ProgressFn`` (sim time, wall time) that knows the run's length and its phase.

    Args:
        total_s: simulated duration of the run [s].
        stream: where to write (stderr).
    """

    def __init__(self, total_s: float, stream: IO[str]) -> None:
        self.total_s, self.stream = total_s, stream
        self.phase: PhaseFn = lambda: None
        self.tty = stream.isatty()
        self._bar: Any = None
        self._last_plain = -1e9

    def attach(self, ctx: TaskContext, parts: TaskParts) -> Handler:
        """An extra-handler factory that hands the task's phase to the bar (a no-op handler)."""
        del ctx
        self.phase = parts.phase
        return Handler()

    def __call__(self, sim_t: float, wall_t: float) -> None:
        """Update the bar, or write a plain line when one is due."""
        if self.tty:
            self._update_bar(sim_t)
        elif wall_t - self._last_plain >= PLAIN_PERIOD_S:
            self._last_plain = wall_t
            self.stream.write(self.line(sim_t, wall_t) + "\n")
            self.stream.flush()

    def line(self, sim_t: float, wall_t: float) -> str:
        """``sim 12.00/90.00 s (13 %)  wall 20.1 s  RTF 0.60  ETA 130 s  phase Search``."""
        rtf = sim_t / wall_t if wall_t > 0 else 0.0
        pct = 100.0 * sim_t / self.total_s if self.total_s > 0 else 100.0
        eta = (self.total_s - sim_t) / rtf if rtf > 0 else float("inf")
        phase = self.phase()
        text = (f"sim {sim_t:7.2f}/{self.total_s:.2f} s ({pct:3.0f} %)  wall {wall_t:7.1f} s"
                f"  RTF {rtf:5.2f}  ETA {eta:5.0f} s")  # fmt: skip
        return text + (f"  phase {phase}" if phase else "")

    def _update_bar(self, sim_t: float) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=round(self.total_s, 2), unit="sim s", file=self.stream,
                             bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s "
                             "[{elapsed}<{remaining}, {rate_fmt}{postfix}]")  # fmt: skip
        self._bar.n = round(min(sim_t, self.total_s), 2)
        self._bar.set_postfix_str(self.phase() or "", refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        """End the bar (a run that ends early leaves it where it stopped)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def make_progress(total_s: float, stream: IO[str]) -> Progress:
    """The progress reporter of ``sag run``."""
    return Progress(total_s, stream)
