"""Test doubles for tree logic: leaves whose statuses are scripted tick by tick.

Like py_trees' ``StatusQueue``, but loadable from XML (``<Scripted script="R,R,S"/>``) and
keeping a journal of every ``initialise`` / ``update`` / ``terminate`` call, so tests can assert
the order in which the tree starts and halts leaves.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from sag_app.tree.ports import Port, PortError
from sag_app.tree.registry import LeafKind, Registry

_LETTERS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}


@dataclass(frozen=True)
class Event:
    """One call on a scripted leaf: ``what`` is initialise | update | terminate."""

    leaf: str
    what: str
    status: Status | None = None


Journal = list[Event]


def parse_script(text: str) -> tuple[Status, ...]:
    """``"R,R,S"`` → (RUNNING, RUNNING, SUCCESS).

    Raises:
        PortError: a letter other than S, F, R.
    """
    letters = [item.strip().upper() for item in text.split(",") if item.strip()]
    unknown = [letter for letter in letters if letter not in _LETTERS]
    if unknown or not letters:
        raise PortError(f"script {text!r} must be a comma list of S, F, R")
    return tuple(_LETTERS[letter] for letter in letters)


class ScriptedLeaf(py_trees.behaviour.Behaviour):
    """Returns the next scripted status on every ``update()``, then ``then`` forever.

    Args:
        name: node name.
        script: statuses as ``"R,R,S"`` (S success, F failure, R running).
        then: status after the script is used up.
        restart: whether ``initialise()`` rewinds the script (a new goal starts over).
    """

    def __init__(self, name: str, script: str, then: str = "S", restart: bool = False) -> None:
        super().__init__(name=name)
        self.script = parse_script(script)
        self.then = parse_script(then)[0]
        self.restart = restart
        self.index = 0
        self.journal: Journal = []

    def setup(self, **kwargs: typing.Any) -> None:
        """Share the tree-wide ``journal`` list when given."""
        journal = kwargs.get("journal")
        if journal is not None:
            self.journal = journal

    def initialise(self) -> None:
        """Record the start; rewind when ``restart``."""
        if self.restart:
            self.index = 0
        self.journal.append(Event(self.name, "initialise"))

    def update(self) -> Status:
        """Next scripted status."""
        status = self.script[self.index] if self.index < len(self.script) else self.then
        self.index += 1
        self.journal.append(Event(self.name, "update", status))
        return status

    def terminate(self, new_status: Status) -> None:
        """Record the stop and the status it stops with."""
        self.journal.append(Event(self.name, "terminate", new_status))


class FlagCondition(py_trees.behaviour.Behaviour):
    """SUCCESS while the blackboard entry behind ``flag`` is truthy, else FAILURE."""

    def __init__(self, name: str, flag: typing.Any) -> None:
        super().__init__(name=name)
        self.flag = flag

    def update(self) -> Status:
        """Read the flag (unset counts as false)."""
        return Status.SUCCESS if self.flag.get(False) else Status.FAILURE


def scripted_registry() -> Registry:
    """A registry with ``Scripted`` (:class:`ScriptedLeaf`) and ``Flag`` (a condition)."""
    registry = Registry()
    registry.register(
        "Scripted",
        ScriptedLeaf,
        (
            Port("script", str, description="comma list of S, F, R"),
            Port("then", str, "S"),
            Port("restart", bool, False),
        ),
    )
    registry.register("Flag", FlagCondition, (Port("flag", bool),), kind=LeafKind.CONDITION)
    return registry
