"""The registry of leaf behaviours a tree file may name by ID.

A leaf class follows the py_trees action contract: its constructor takes ``name`` plus its
ports as keyword arguments (literals already converted, ``{key}`` ports as
:class:`~sag_app.tree.ports.BlackboardRef`), so a tree can be built and rendered without a
simulator; :meth:`setup` receives the handles.
"""

from __future__ import annotations

import enum
import inspect
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from py_trees.behaviour import Behaviour

from sag_app.errors import SagError
from sag_app.tree.ports import Port

LeafFactory = Callable[..., Behaviour]

#: node names BehaviorTree.CPP defines itself; a leaf may not reuse them
BUILTIN_IDS: frozenset[str] = frozenset(
    {
        "Sequence",
        "Fallback",
        "ReactiveSequence",
        "ReactiveFallback",
        "Parallel",
        "Inverter",
        "ForceSuccess",
        "ForceFailure",
        "RetryUntilSuccessful",
        "Repeat",
        "Timeout",
        "Delay",
        "SubTree",
        "AlwaysSuccess",
        "AlwaysFailure",
        "Sleep",
        "Action",
        "Condition",
    }
)


class LeafKind(enum.Enum):
    """BehaviorTree.CPP leaf category (only informative: both tick the same way)."""

    ACTION = "Action"
    CONDITION = "Condition"


class RegistryError(SagError):
    """A leaf registration is inconsistent (programming error, not user input)."""


@dataclass(frozen=True)
class LeafSpec:
    """A registered leaf: how to build it and which ports it takes."""

    node_id: str
    factory: LeafFactory
    ports: Mapping[str, Port]
    kind: LeafKind
    description: str

    def describe_ports(self) -> str:
        """Comma-separated port signatures, or ``(none)``."""
        if not self.ports:
            return "(none)"
        return ", ".join(port.signature() for port in self.ports.values())


class Registry:
    """Leaf IDs → factories and port declarations."""

    def __init__(self) -> None:
        self._specs: dict[str, LeafSpec] = {}

    def register(
        self,
        node_id: str,
        factory: LeafFactory,
        ports: Iterable[Port] = (),
        *,
        kind: LeafKind = LeafKind.ACTION,
        description: str = "",
    ) -> None:
        """Register a leaf.

        Args:
            node_id: the XML tag (and ``ID`` of ``<Action>``/``<Condition>``).
            factory: called as ``factory(name=..., **ports)``; usually the leaf class.
            ports: the typed parameters; ``name`` is reserved.
            kind: action or condition.
            description: one line for listings.

        Raises:
            RegistryError: duplicate ID, built-in name, or bad port list.
        """
        if node_id in BUILTIN_IDS:
            raise RegistryError(f"'{node_id}' is a BehaviorTree.CPP built-in node name")
        if node_id in self._specs:
            raise RegistryError(f"leaf '{node_id}' is already registered")
        declared = tuple(ports)
        table = {port.name: port for port in declared}
        if len(table) != len(declared):
            raise RegistryError(f"leaf '{node_id}' declares a port twice")
        if "name" in table or "ID" in table or any(name.startswith("_") for name in table):
            raise RegistryError(f"leaf '{node_id}': 'name', 'ID' and '_...' are reserved")
        _check_signature(node_id, factory, table)
        self._specs[node_id] = LeafSpec(node_id, factory, table, kind, description)

    def __contains__(self, node_id: object) -> bool:
        return node_id in self._specs

    def spec(self, node_id: str) -> LeafSpec:
        """The registration of ``node_id``.

        Raises:
            KeyError: unknown ID.
        """
        return self._specs[node_id]

    @property
    def ids(self) -> tuple[str, ...]:
        """Registered leaf IDs, sorted."""
        return tuple(sorted(self._specs))

    def build(self, node_id: str, name: str, params: Mapping[str, Any]) -> Behaviour:
        """Instantiate a leaf with already validated parameters."""
        return self._specs[node_id].factory(name=name, **params)


def _check_signature(node_id: str, factory: LeafFactory, ports: Mapping[str, Port]) -> None:
    """Fail at registration, not at load time, when the factory cannot take the ports."""
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # builtins without introspectable signatures
        return
    try:
        signature.bind(name=node_id, **dict.fromkeys(ports))
    except TypeError as exc:
        raise RegistryError(f"leaf '{node_id}': factory cannot take name + ports: {exc}") from None
