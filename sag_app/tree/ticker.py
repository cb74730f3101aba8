"""Ticking a loaded tree on simulation time (what the sim loop's tree consumer calls).

The sim loop decides *when* the tree ticks (every ``tree_period_s`` = 20 ms of sim time by
default); :class:`TreeTicker` makes each tick see that sim time: its :class:`ManualClock` is
set to the snapshot time before the tick and is the ``clock`` handed to every node's
``setup()``, so Timeout / Delay / Sleep and any leaf measuring durations use sim time.
"""

from __future__ import annotations

import typing

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from sag_app.tree.clock import ManualClock
from sag_app.tree.render import status_snapshot


class TreeTicker:
    """A tree, its sim clock and its tick count.

    Like BehaviorTree.CPP's ``tickWhileRunning`` (and unlike a bare py_trees tree, which would
    start the mission over), once the root has finished with SUCCESS or FAILURE further ticks
    do nothing unless ``restart_when_done`` is set.

    Args:
        root: root behaviour, e.g. from :func:`~sag_app.tree.loader.load_tree`.
        restart_when_done: tick a finished tree again (it starts from scratch).
    """

    def __init__(self, root: Behaviour, *, restart_when_done: bool = False) -> None:
        self.root = root
        self.clock = ManualClock()
        self.tree = py_trees.trees.BehaviourTree(root)
        self.restart_when_done = restart_when_done
        self.n_ticks = 0

    @property
    def done(self) -> bool:
        """Whether the root has finished (SUCCESS or FAILURE)."""
        return self.root.status in (Status.SUCCESS, Status.FAILURE)

    def setup(self, **handles: typing.Any) -> None:
        """Run every node's ``setup()`` with ``handles`` plus ``clock=self.clock``."""
        self.tree.setup(clock=self.clock, **handles)

    def tick(self, t: float) -> Status:
        """Tick once at sim time ``t`` [s] (non-decreasing) and return the root status.

        A finished tree is not ticked again (see the class docstring).
        """
        self.clock.set(t)
        if self.done and not self.restart_when_done:
            return self.status
        tree = self.tree
        if tree.visitors or tree.pre_tick_handlers or tree.post_tick_handlers:
            tree.tick()
        else:  # BehaviourTree.tick without its two walks over the tree for visitors (none)
            for _ in self.root.tick():
                pass
            tree.count += 1
        self.n_ticks += 1
        return self.status

    @property
    def status(self) -> Status:
        """Status of the root after the last tick."""
        return typing.cast(Status, self.root.status)

    def active_path(self) -> tuple[str, ...]:
        """Names from the root down to the deepest node still RUNNING (the current phase)."""
        path: list[str] = []
        node: Behaviour | None = self.root
        while node is not None and node.status == Status.RUNNING:
            path.append(node.name)
            node = next((c for c in node.children if c.status == Status.RUNNING), None)
        return tuple(path)

    def snapshot(self) -> str:
        """Unicode picture of the tree with statuses (see :func:`status_snapshot`)."""
        return status_snapshot(self.root)

    def halt(self) -> None:
        """Stop every running node (their ``terminate(INVALID)`` releases what they own)."""
        if self.root.status != Status.INVALID:
            self.root.stop(Status.INVALID)
