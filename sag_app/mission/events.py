"""What the tree sensed about the grasp, in time order (``grasp_events`` in metrics.json)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class GraspEvent(enum.Enum):
    """A sensed change of the grasp (:class:`~sag_app.mission.held.GraspHeld`)."""

    HELD = "held"  # the hand senses the object
    MISSED = "missed"  # the gripper closed on nothing
    DROPPED = "dropped"  # an object that was held is no longer sensed
    OUT_OF_REACH = "out_of_reach"  # the grasp is beyond the arm from where the robot can stand


@dataclass(frozen=True)
class EventEntry:
    """One event at sim time ``t`` [s]."""

    t: float
    kind: GraspEvent


class EventLog:
    """Sensed grasp events; HELD is recorded when it starts, not on every check.

    Attributes:
        entries: the events, oldest first.
    """

    def __init__(self) -> None:
        self.entries: list[EventEntry] = []

    def record(self, t: float, kind: GraspEvent) -> None:
        """Add ``kind`` at ``t`` (a HELD right after a HELD is the same hold: skipped)."""
        if kind is GraspEvent.HELD and self.last is GraspEvent.HELD:
            return
        self.entries.append(EventEntry(round(t, 3), kind))

    @property
    def last(self) -> GraspEvent | None:
        """The kind of the newest event, or None."""
        return self.entries[-1].kind if self.entries else None

    def as_list(self) -> list[dict[str, object]]:
        """``[{"t": ..., "event": ...}, ...]`` for metrics.json."""
        return [{"t": e.t, "event": e.kind.value} for e in self.entries]
