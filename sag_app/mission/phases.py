"""The ordered log of mission phases (``phases`` in metrics.json), from the tree's active path."""

from __future__ import annotations

from collections.abc import Sequence

PHASES = ("Search", "Approach", "Grasp")  # the SubTree node names of trees/sag.xml
FINISH = "Finish"  # after the last phase: the carry
PHASE_ORDER = (*PHASES, FINISH)  # the phases in mission order
SAFE_STOP = "SafeStop"  # the SubTree that folds the arm once the legs stopped for a motor


class PhaseLog:
    """Turns the tree's running path into ``[{name, t_start, t_end}, ...]``.

    A phase is the first name of ``names`` found on the active path (the SubTree nodes Search,
    Approach, Grasp). A tick whose path holds none of them continues the current phase (e.g.
    the one tick in which a retry restarts the mission after a loss), unless the tree reports
    the last phase finished: then the phase is "Finish" (the final carry posture).
    """

    def __init__(self, names: Sequence[str], other: str = FINISH) -> None:
        self.names = tuple(names)
        self.other = other
        self.entries: list[dict[str, object]] = []

    @property
    def current(self) -> str | None:
        """Name of the phase in progress, or None."""
        return str(self.entries[-1]["name"]) if self.entries else None

    def update(
        self, t: float, active_path: Sequence[str], done: bool, finished: bool = False
    ) -> None:
        """Fold in the active path of the tick at time ``t`` [s].

        Args:
            t: tick time [s].
            active_path: names from the root to the deepest RUNNING node.
            done: the tree has stopped (SUCCESS or FAILURE at the root).
            finished: the last of ``names`` has succeeded.
        """
        if done:
            self._close(t)
            return
        name = next((n for n in active_path if n in self.names), None)
        if name is None:
            if not finished and self.entries:
                return
            name = self.other
        if name != self.current or (self.entries and self.entries[-1]["t_end"] is not None):
            self._close(t)
            self.entries.append({"name": name, "t_start": round(t, 3), "t_end": None})

    def _close(self, t: float) -> None:
        if self.entries and self.entries[-1]["t_end"] is None:
            self.entries[-1]["t_end"] = round(t, 3)

    def as_list(self) -> list[dict[str, object]]:
        """A copy for metrics.json (the open phase, if any, has ``t_end`` None)."""
        return [dict(e) for e in self.entries]

    def sequence(self) -> list[str]:
        """Just the phase names, in order."""
        return [str(e["name"]) for e in self.entries]
