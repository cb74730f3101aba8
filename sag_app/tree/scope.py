"""Blackboard scopes of tree instances: where a ``{key}`` lands after SubTree remapping.

BehaviorTree.CPP gives every SubTree instance its own blackboard. Its ports are connected to
the parent with ``<SubTree ID="X" target="{obj}"/>`` (subtree key ``target`` is the parent's
``obj``), ``target="{=}"`` (same name), ``target="literal"`` (a constant) or
``_autoremap="true"`` (every unmapped key goes to the parent's key of the same name);
``{@key}`` addresses the main tree's blackboard. Here this is resolved once, at load time, to
absolute py_trees blackboard keys, so nothing is copied at run time.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

ROOT_NAMESPACE = "/"


@dataclass(frozen=True)
class BlackboardKey:
    """An absolute py_trees blackboard key."""

    path: str


@dataclass(frozen=True)
class LiteralText:
    """A constant that a SubTree remapping put in place of a key."""

    text: str


Binding = BlackboardKey | LiteralText


@dataclass(frozen=True)
class Scope:
    """The blackboard of one tree instance.

    Attributes:
        namespace: prefix of the instance's private keys, ``/`` for the main tree.
        remaps: subtree key → binding in the parent (already resolved).
        parent: scope of the including tree, None for the main tree.
        autoremap: unmapped keys resolve in the parent.
        asked: every key resolved in this scope so far (to find remaps nothing uses).
    """

    namespace: str = ROOT_NAMESPACE
    remaps: Mapping[str, Binding] = field(default_factory=dict)
    parent: Scope | None = None
    autoremap: bool = False
    asked: set[str] = field(default_factory=set, compare=False)

    def resolve(self, key: str) -> Binding:
        """Binding of ``key`` (without braces) as seen from this tree instance."""
        self.asked.add(key)
        if key.startswith("@"):
            return BlackboardKey(ROOT_NAMESPACE + key[1:])
        if key in self.remaps:
            return self.remaps[key]
        if self.autoremap and self.parent is not None:
            return self.parent.resolve(key)
        return BlackboardKey(self.namespace + key)

    def child(self, namespace: str, remaps: Mapping[str, Binding], autoremap: bool) -> Scope:
        """Scope of a SubTree instance included from this one."""
        return Scope(namespace, dict(remaps), self, autoremap)

    def unused_remaps(self) -> list[str]:
        """Remapped ports that no node of this tree instance has used."""
        return sorted(set(self.remaps) - self.asked)
