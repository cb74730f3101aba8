"""Run one tree in our loader (py_trees) and in BehaviorTree.CPP 4, recording every tick.

Every leaf is a ``<Step name="..."/>``: each time it is ticked it returns the next letter of its
script (S success, F failure, R running; the last letter repeats once the script is used up).
The script position belongs to the leaf *name* and runs on across restarts, so both engines see
the same sequence however often a leaf is restarted. A :class:`Trace` holds, per tree tick,
the root status and the ordered leaf events: ``("tick", leaf, letter)`` and ``("halt", leaf)``
(a halt is the stop of a RUNNING leaf: BT.CPP's ``onHalted``, our ``terminate(INVALID)``).

BT.CPP ticks with ``tickExactlyOnce``; with ``realtime`` the ticks are paced on the wall clock
every ``period_s`` (its Timeout / Delay run on wall-clock timers), while our tree always sees
sim time ``k * period_s`` at tick ``k``.
"""

from __future__ import annotations

import threading
import time
import typing
from dataclasses import dataclass, field

import py_trees
import pytest
from py_trees.common import Status

from sag_app.tree.btcpp import btcpp_document
from sag_app.tree.loader import load_tree_string
from sag_app.tree.ports import Port
from sag_app.tree.registry import Registry
from sag_app.tree.ticker import TreeTicker
from sag_app.tree.xml_parser import parse_xml_string

LeafEvent = tuple[str, ...]
#: one tree tick: root status letter (S, F, R) and the leaf events in order
TickRecord = tuple[str, tuple[LeafEvent, ...]]
Trace = list[TickRecord]

_LETTER_STATUS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}


@dataclass
class ScriptBook:
    """Leaf scripts by name, their positions, and the events since the last :meth:`take`."""

    scripts: typing.Mapping[str, str]
    positions: dict[str, int] = field(default_factory=dict)
    events: list[LeafEvent] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def next(self, leaf: str) -> str:
        """The letter for this tick of ``leaf``; records the tick."""
        script = self.scripts[leaf]
        with self.lock:
            position = self.positions.get(leaf, 0)
            self.positions[leaf] = position + 1
            letter = script[min(position, len(script) - 1)]
            self.events.append(("tick", leaf, letter))
        return letter

    def halt(self, leaf: str) -> None:
        """Record the halt of a running ``leaf``."""
        with self.lock:
            self.events.append(("halt", leaf))

    def take(self) -> tuple[LeafEvent, ...]:
        """The events since the last call."""
        with self.lock:
            taken, self.events = tuple(self.events), []
        return taken


class Step(py_trees.behaviour.Behaviour):
    """Our scripted leaf: the letters come from the :class:`ScriptBook` given to ``setup``.

    ``key`` is an optional port (its value is not used) so that SubTree remapping has a port
    to remap; the BT.CPP document drops it (see :func:`sag_app.tree.btcpp.btcpp_document`).
    """

    def __init__(self, name: str, key: typing.Any = "") -> None:
        super().__init__(name=name)
        self.key = key
        self.book: ScriptBook | None = None

    def setup(self, **kwargs: typing.Any) -> None:
        self.book = kwargs["book"]

    def update(self) -> Status:
        assert self.book is not None
        return _LETTER_STATUS[self.book.next(self.name)]

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            assert self.book is not None
            self.book.halt(self.name)


def step_registry() -> Registry:
    """Our registry with the one leaf ``Step``."""
    registry = Registry()
    registry.register("Step", Step, (Port("key", str, ""),))
    return registry


def document(body: str, *, extra: str = "") -> str:
    """A BT.CPP v4 document whose main tree ``Main`` is ``body``; ``extra`` adds trees."""
    return (
        '<root BTCPP_format="4" main_tree_to_execute="Main">\n'
        f'<BehaviorTree ID="Main">\n{body}\n</BehaviorTree>\n{extra}</root>\n'
    )


def run_sag(xml: str, scripts: typing.Mapping[str, str], n_ticks: int, period_s: float) -> Trace:
    """Tick ``xml`` in our loader until the root finishes or ``n_ticks`` ticks."""
    book = ScriptBook(scripts)
    ticker = TreeTicker(load_tree_string(xml, step_registry()))
    ticker.setup(book=book)
    trace: Trace = []
    for k in range(n_ticks):
        status = ticker.tick(k * period_s)
        trace.append((status.name[0], book.take()))
        if ticker.done:
            break
    return trace


def run_btcpp(
    xml: str,
    scripts: typing.Mapping[str, str],
    n_ticks: int,
    period_s: float,
    *,
    realtime: bool = False,
) -> Trace:
    """Tick ``xml`` in BehaviorTree.CPP until the root finishes or ``n_ticks`` ticks.

    Args:
        xml: the document (our form; it goes through :func:`btcpp_document`).
        scripts: leaf letters by name.
        n_ticks: most ticks.
        period_s: wall-clock tick period [s] when ``realtime``.
        realtime: pace the ticks on the wall clock (for Timeout / Delay).
    """
    import behaviortreepy as bt

    book = ScriptBook(scripts)
    letters = {"S": bt.NodeStatus.SUCCESS, "F": bt.NodeStatus.FAILURE, "R": bt.NodeStatus.RUNNING}

    def on_tick(node: typing.Any) -> typing.Any:
        return letters[book.next(node.name())]

    def on_halted(node: typing.Any) -> None:
        book.halt(node.name())

    factory = bt.BehaviorTreeFactory()
    factory.register_simple_stateful_action("Step", on_tick, on_tick, on_halted)
    tree = factory.create_tree_from_text(btcpp_document(parse_xml_string(xml), step_registry()))
    trace: Trace = []
    start = time.monotonic()
    for k in range(n_ticks):
        if realtime:
            time.sleep(max(0.0, start + k * period_s - time.monotonic()))
        status = tree.tick_exactly_once()
        trace.append((status.name[0], book.take()))
        if status in (bt.NodeStatus.SUCCESS, bt.NodeStatus.FAILURE):
            break
    tree.halt_tree()
    return trace


def _event_text(event: LeafEvent) -> str:
    return f"{event[0]} {event[1]}" + (f"={event[2]}" if len(event) > 2 else "")


def format_trace(trace: Trace) -> str:
    """One line per tick, for assertion messages."""
    lines = []
    for k, (status, events) in enumerate(trace):
        lines.append(f"  tick {k + 1}: {status} | " + ", ".join(map(_event_text, events)))
    return "\n".join(lines)


def require_btcpp() -> None:
    """Skip the calling test module, saying why, where BehaviorTree.CPP cannot be loaded."""
    pytest.importorskip(
        "behaviortreepy",
        reason="behaviortreepy (BehaviorTree.CPP 4 bindings) is not installed or does not load "
        "(wheels: Linux x86_64 only); the conformance suite needs the real engine",
        exc_type=ImportError,  # also a wheel that is installed but does not load
    )
