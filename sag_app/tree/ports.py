"""Typed, validated leaf parameters ("ports" in BehaviorTree.CPP) and blackboard references.

An XML attribute of a leaf is either a literal (``speed="0.3"``), converted and range-checked at
load time, or a blackboard reference (``target="{obj}"``), resolved at load time to an absolute
py_trees blackboard key (SubTree remapping is applied then) and read or written at run time
through a :class:`BlackboardRef`.
"""

from __future__ import annotations

import enum
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import py_trees

#: a blackboard key as BehaviorTree.CPP accepts it; ``@`` addresses the main tree's blackboard
KEY_PATTERN: Final = re.compile(r"@?[A-Za-z_][A-Za-z0-9_]*")
_REF_PATTERN: Final = re.compile(r"\{(.*)\}")
_TRUE: Final = frozenset({"true", "1"})
_FALSE: Final = frozenset({"false", "0"})


class PortError(ValueError):
    """A port value is invalid; the loader adds file and line."""


class PortDirection(enum.Enum):
    """Data flow of a port, as in BehaviorTree.CPP (InputPort / OutputPort / BidirectionalPort)."""

    IN = "in"
    OUT = "out"
    INOUT = "inout"


_REQUIRED: Final = object()


@dataclass(frozen=True)
class Port:
    """Declaration of one leaf parameter.

    Attributes:
        name: attribute name in the XML.
        type: ``int``, ``float``, ``bool``, ``str``, an :class:`enum.Enum` subclass (literals
            are parsed for these), or any other class (only a ``{key}`` reference is accepted).
        default: value when the attribute is absent; leave unset for a required port.
        low: inclusive lower bound for ``int``/``float`` literals.
        high: inclusive upper bound for ``int``/``float`` literals.
        direction: IN ports take a literal or a ``{key}``; OUT and INOUT ports need a ``{key}``.
        description: one line shown when listing valid ports.
        literal_only: a literal (or a SubTree remapping to one) only, no ``{key}``: for a leaf
            that takes the value when it is built, before any blackboard entry exists.
    """

    name: str
    type: type = float
    default: Any = _REQUIRED
    low: float | None = None
    high: float | None = None
    direction: PortDirection = PortDirection.IN
    description: str = ""
    literal_only: bool = False

    @property
    def required(self) -> bool:
        """Whether the XML must set this port."""
        return self.default is _REQUIRED

    @property
    def takes_literal(self) -> bool:
        """Whether a literal value (not a ``{key}``) is acceptable."""
        return self.direction is PortDirection.IN and _is_parsable(self.type)

    def signature(self) -> str:
        """Short human-readable form, e.g. ``speed: float in [0, 1] = 0.3``."""
        text = f"{self.name}: {_type_name(self.type)}"
        if self.low is not None or self.high is not None:
            low = "-inf" if self.low is None else f"{self.low:g}"
            high = "inf" if self.high is None else f"{self.high:g}"
            text += f" in [{low}, {high}]"
        if self.direction is not PortDirection.IN:
            text += f" ({self.direction.value}, {{key}})"
        if not self.required:
            text += f" = {_show(self.default)}"
        return text

    def convert(self, text: str) -> Any:
        """Convert and validate a literal attribute value.

        Raises:
            PortError: not convertible to the port type, or out of range.
        """
        if not self.takes_literal:
            raise PortError(
                f"port '{self.name}' needs a blackboard reference {{key}}, got {text!r}"
            )
        value = _parse_literal(self.type, text.strip())
        if isinstance(value, int | float) and not isinstance(value, bool):
            self._check_range(value)
        return value

    def _check_range(self, value: float) -> None:
        below = self.low is not None and value < self.low
        above = self.high is not None and value > self.high
        if below or above or (isinstance(value, float) and not math.isfinite(value)):
            raise PortError(f"port '{self.name}' = {value:g} is out of range ({self.signature()})")


def parse_key_reference(text: str) -> str | None:
    """Return ``key`` for an attribute ``"{key}"``, ``None`` for a literal.

    Raises:
        PortError: braces around something that is not a valid key.
    """
    match = _REF_PATTERN.fullmatch(text.strip())
    if match is None:
        return None
    key = match.group(1)
    if key != "=" and KEY_PATTERN.fullmatch(key) is None:
        raise PortError(f"invalid blackboard key {text!r}; keys look like {{name}} or {{@name}}")
    return key


def _is_parsable(kind: type) -> bool:
    return kind in (int, float, bool, str) or issubclass(kind, enum.Enum)


def _type_name(kind: type) -> str:
    if issubclass(kind, enum.Enum):
        return "|".join(str(member.value) for member in kind)
    return kind.__name__


def _show(value: Any) -> str:
    return str(value.value) if isinstance(value, enum.Enum) else repr(value)


def _parse_literal(kind: type, text: str) -> Any:
    if kind is str:
        return text
    if kind is bool:
        return _parse_bool(text)
    if issubclass(kind, enum.Enum):
        return _parse_enum(kind, text)
    converter: Callable[[str], Any] = kind
    try:
        return converter(text)
    except ValueError:
        raise PortError(f"{text!r} is not a valid {kind.__name__}") from None


def _parse_bool(text: str) -> bool:
    lowered = text.lower()
    if lowered in _TRUE:
        return True
    if lowered in _FALSE:
        return False
    raise PortError(f"{text!r} is not a bool; use true or false")


def _parse_enum(kind: type[enum.Enum], text: str) -> enum.Enum:
    for member in kind:
        if text in (str(member.value), member.name):
            return member
    raise PortError(f"{text!r} is not one of {_type_name(kind)}")


class BlackboardRef:
    """Run-time access to the blackboard entry bound to a port.

    Attributes:
        port: the port declaration.
        key: absolute py_trees blackboard key (``/...``), after SubTree remapping.
    """

    def __init__(self, port: Port, key: str, owner: str) -> None:
        self.port = port
        self.key = key
        self._client = py_trees.blackboard.Client(name=f"{owner}.{port.name}")
        access = {
            PortDirection.IN: py_trees.common.Access.READ,
            PortDirection.OUT: py_trees.common.Access.WRITE,
            PortDirection.INOUT: py_trees.common.Access.WRITE,
        }[port.direction]
        self._client.register_key(key=key, access=access)

    def __repr__(self) -> str:
        return f"BlackboardRef({self.port.name!r} -> {self.key!r})"

    def exists(self) -> bool:
        """Whether the entry has been written."""
        return self._client.exists(self.key)

    def get(self, default: Any = _REQUIRED) -> Any:
        """Read the entry.

        Args:
            default: returned when the entry is unset; without it an unset entry raises.

        Raises:
            KeyError: the entry is unset and no default was given.
        """
        if not self._client.exists(self.key):
            if default is _REQUIRED:
                raise KeyError(f"blackboard entry {self.key!r} (port '{self.port.name}') is unset")
            return default
        return self._client.get(self.key)

    def set(self, value: Any) -> None:
        """Write the entry (OUT and INOUT ports only)."""
        self._client.set(self.key, value, overwrite=True)


def read_port(value: Any, default: Any = _REQUIRED) -> Any:
    """Value of a parameter that may be a literal or a :class:`BlackboardRef`."""
    if isinstance(value, BlackboardRef):
        return value.get(default)
    return value
