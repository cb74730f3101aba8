"""BehaviorTree.CPP built-in leaves that need more than py_trees' Success / Failure."""

from __future__ import annotations

import typing

import py_trees
from py_trees.common import Status

from sag_app.tree.clock import Clock, ClockUser


class Sleep(ClockUser, py_trees.behaviour.Behaviour):
    """RUNNING until ``msec`` of simulation time has passed since it started, then SUCCESS.

    Args:
        name: node name.
        msec: duration [ms].
        clock: simulation clock; may also come from ``setup(clock=...)``.
    """

    def __init__(self, name: str, msec: int, clock: Clock | None = None) -> None:
        super().__init__(name=name)
        self.duration = msec / 1000.0
        self.bind_clock(clock)
        self.start_time = 0.0

    def setup(self, **kwargs: typing.Any) -> None:
        """Take ``clock`` from the setup handles when given."""
        self.bind_clock(kwargs.get("clock"))

    def initialise(self) -> None:
        """Start timing."""
        self.start_time = self.now()

    def update(self) -> Status:
        """SUCCESS once the duration has elapsed."""
        remaining = self.duration - (self.now() - self.start_time)
        if remaining <= 1e-9:
            return Status.SUCCESS
        self.feedback_message = f"{remaining:.3f} s left"
        return Status.RUNNING
