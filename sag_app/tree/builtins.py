"""The BehaviorTree.CPP v4 built-in nodes we accept, with their ports, arity and py_trees mapping.

| BT.CPP | py_trees |
|---|---|
| Sequence / Fallback | Sequence(memory=True) / Selector(memory=True) |
| ReactiveSequence / ReactiveFallback | Sequence(memory=False) / Selector(memory=False) |
| Parallel success_count failure_count | :class:`~sag_app.tree.parallel.ThresholdParallel` |
| Inverter / ForceSuccess / ForceFailure | Inverter / FailureIsSuccess / SuccessIsFailure |
| RetryUntilSuccessful num_attempts | :class:`~sag_app.tree.decorators.RetryUntilSuccessful` |
| Repeat num_cycles | :class:`~sag_app.tree.decorators.Repeat` |
| Timeout msec / Delay delay_msec | sim-clock decorators in :mod:`sag_app.tree.decorators` |
| AlwaysSuccess / AlwaysFailure | py_trees Success / Failure |
| Sleep msec | :class:`~sag_app.tree.leaves.Sleep` |

Port names and required attributes are BehaviorTree.CPP's, so our files load there unchanged.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour

from sag_app.tree.clock import Clock
from sag_app.tree.decorators import Delay, Repeat, RetryUntilSuccessful, Timeout
from sag_app.tree.leaves import Sleep
from sag_app.tree.parallel import ThresholdParallel, resolve_threshold
from sag_app.tree.ports import Port


@dataclass(frozen=True)
class NodeArgs:
    """What a built-in's builder receives: validated ports, built children, the clock."""

    name: str
    params: Mapping[str, Any]
    children: Sequence[Behaviour]
    clock: Clock | None


Builder = Callable[[NodeArgs], Behaviour]
Checker = Callable[[Mapping[str, Any], int], str | None]


class Arity(enum.Enum):
    """How many children a built-in takes."""

    NONE = "no children"
    ONE = "exactly one child"
    MANY = "at least one child"


@dataclass(frozen=True)
class BuiltinSpec:
    """A built-in node: ports (literals only), arity, builder and an optional extra check."""

    tag: str
    arity: Arity
    build: Builder
    ports: tuple[Port, ...] = ()
    check: Checker | None = None

    @property
    def port_table(self) -> dict[str, Port]:
        """Ports by name."""
        return {port.name: port for port in self.ports}


def _composite(kind: type, memory: bool) -> Builder:
    return lambda a: kind(name=a.name, memory=memory, children=list(a.children))


def _decorator(kind: type) -> Builder:
    return lambda a: kind(name=a.name, child=a.children[0])


def _parallel(a: NodeArgs) -> Behaviour:
    return ThresholdParallel(
        a.name, a.params["success_count"], a.params["failure_count"], list(a.children)
    )


def _check_parallel(params: Mapping[str, Any], n_children: int) -> str | None:
    for label in ("success_count", "failure_count"):
        threshold = resolve_threshold(params[label], n_children)
        if not 1 <= threshold <= n_children:
            return (
                f"Parallel {label}={params[label]} resolves to {threshold} with {n_children} "
                f"children; valid: 1..{n_children}, or -1..-{n_children} counted from all"
            )
    return None


def _check_attempts(params: Mapping[str, Any], _n: int) -> str | None:
    if params["num_attempts"] == 0:
        return "RetryUntilSuccessful num_attempts=0 never runs the child; use >= 1 or -1"
    return None


def _check_cycles(params: Mapping[str, Any], _n: int) -> str | None:
    if params["num_cycles"] == 0:
        return "Repeat num_cycles=0 never runs the child; use >= 1 or -1"
    return None


def _repeat(a: NodeArgs) -> Behaviour:
    return Repeat(a.name, a.children[0], a.params["num_cycles"])


def _retry(a: NodeArgs) -> Behaviour:
    return RetryUntilSuccessful(a.name, a.children[0], a.params["num_attempts"])


def _timeout(a: NodeArgs) -> Behaviour:
    return Timeout(a.name, a.children[0], a.params["msec"], a.clock)


def _delay(a: NodeArgs) -> Behaviour:
    return Delay(a.name, a.children[0], a.params["delay_msec"], a.clock)


def _sleep(a: NodeArgs) -> Behaviour:
    return Sleep(a.name, a.params["msec"], a.clock)


def _leaf(kind: type) -> Builder:
    return lambda a: kind(name=a.name)


_SEQUENCE = py_trees.composites.Sequence
_SELECTOR = py_trees.composites.Selector
_DECO = py_trees.decorators

BUILTINS: Mapping[str, BuiltinSpec] = {
    spec.tag: spec
    for spec in (
        BuiltinSpec("Sequence", Arity.MANY, _composite(_SEQUENCE, True)),
        BuiltinSpec("Fallback", Arity.MANY, _composite(_SELECTOR, True)),
        BuiltinSpec("ReactiveSequence", Arity.MANY, _composite(_SEQUENCE, False)),
        BuiltinSpec("ReactiveFallback", Arity.MANY, _composite(_SELECTOR, False)),
        BuiltinSpec(
            "Parallel",
            Arity.MANY,
            _parallel,
            (Port("success_count", int, -1), Port("failure_count", int, 1)),
            _check_parallel,
        ),
        BuiltinSpec("Inverter", Arity.ONE, _decorator(_DECO.Inverter)),
        BuiltinSpec("ForceSuccess", Arity.ONE, _decorator(_DECO.FailureIsSuccess)),
        BuiltinSpec("ForceFailure", Arity.ONE, _decorator(_DECO.SuccessIsFailure)),
        BuiltinSpec(
            "RetryUntilSuccessful",
            Arity.ONE,
            _retry,
            (Port("num_attempts", int, low=-1, description="-1 = unlimited"),),
            _check_attempts,
        ),
        BuiltinSpec(
            "Repeat",
            Arity.ONE,
            _repeat,
            (Port("num_cycles", int, low=-1, description="-1 = unlimited"),),
            _check_cycles,
        ),
        BuiltinSpec("Timeout", Arity.ONE, _timeout, (Port("msec", int, low=1),)),
        BuiltinSpec("Delay", Arity.ONE, _delay, (Port("delay_msec", int, low=0),)),
        BuiltinSpec("AlwaysSuccess", Arity.NONE, _leaf(py_trees.behaviours.Success)),
        BuiltinSpec("AlwaysFailure", Arity.NONE, _leaf(py_trees.behaviours.Failure)),
        BuiltinSpec("Sleep", Arity.NONE, _sleep, (Port("msec", int, low=0),)),
    )
}
