"""A bridge to BehaviorTree.CPP 4 itself, through the optional ``behaviortreepy`` bindings.

Used by ``sag tree --check`` (does BT.CPP accept the file?) and by the conformance tests (do
both engines tick a tree the same way?). ``behaviortreepy`` is a test dependency: every function
here that needs it calls :func:`import_btcpp` and the callers decide what to do without it.

The bindings register leaves with an empty port list, and BT.CPP refuses an attribute that is
not a declared port. So the document handed to BT.CPP is ours with the port attributes of our
registered leaves removed (:func:`btcpp_document`); our loader checks those ports itself. The
rewrite keeps every element on its original line, so BT.CPP's line numbers stay meaningful.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from types import ModuleType
from typing import Any
from xml.sax.saxutils import quoteattr

from sag_app.tree.loader import GENERIC_TAGS
from sag_app.tree.registry import LeafKind, Registry
from sag_app.tree.xml_parser import XmlElement

#: the PyPI distribution with the BehaviorTree.CPP 4 bindings
BTCPP_DISTRIBUTION = "behaviortreepy"


def import_btcpp() -> ModuleType | None:
    """The ``behaviortreepy`` module, or None when it is not installed (or will not load)."""
    try:
        return importlib.import_module(BTCPP_DISTRIBUTION)
    except ImportError:
        return None


def btcpp_document(root: XmlElement, registry: Registry) -> str:
    """Our parsed document as XML text for BT.CPP: leaf port attributes dropped, lines kept.

    Args:
        root: the parsed ``<root>`` element.
        registry: our leaves; only their elements lose attributes (``name`` and ``ID`` stay).

    Returns:
        An XML document whose every start tag is on the line it had in the source.
    """
    parts: list[str] = []
    line = [1]

    def emit(element: XmlElement) -> None:
        if element.line > line[0]:
            parts.append("\n" * (element.line - line[0]))
            line[0] = element.line
        attrs = _btcpp_attrs(element, registry)
        text = "".join(f" {key}={quoteattr(value)}" for key, value in attrs.items())
        if not element.children:
            parts.append(f"<{element.tag}{text}/>")
            return
        parts.append(f"<{element.tag}{text}>")
        for child in element.children:
            emit(child)
        parts.append(f"</{element.tag}>")

    emit(root)
    return "".join(parts) + "\n"


def _leaf_id(element: XmlElement, registry: Registry) -> str | None:
    node_id = element.attrs.get("ID", "") if element.tag in GENERIC_TAGS else element.tag
    return node_id if node_id in registry else None


def _btcpp_attrs(element: XmlElement, registry: Registry) -> dict[str, str]:
    if _leaf_id(element, registry) is None:
        return dict(element.attrs)
    return {key: value for key, value in element.attrs.items() if key in ("ID", "name")}


def register_dummy_leaves(factory: Any, bt: ModuleType, registry: Registry) -> None:
    """Register every leaf of ``registry`` in a BT.CPP factory as a node returning SUCCESS.

    Actions become simple actions, conditions simple conditions.
    """
    for node_id in registry.ids:
        if registry.spec(node_id).kind is LeafKind.CONDITION:
            factory.register_simple_condition(node_id, _succeed(bt))
        else:
            factory.register_simple_action(node_id, _succeed(bt))


def _succeed(bt: ModuleType) -> Callable[[Any], Any]:
    return lambda _node: bt.NodeStatus.SUCCESS


def btcpp_load_error(root: XmlElement, registry: Registry) -> str | None:
    """Whether BT.CPP 4 builds the main tree of this document.

    Args:
        root: the parsed ``<root>`` element.
        registry: our leaves, registered in BT.CPP as dummies.

    Returns:
        None when BT.CPP builds the tree, else its error message.

    Raises:
        ImportError: ``behaviortreepy`` is not installed.
    """
    bt = import_btcpp()
    if bt is None:
        raise ImportError(f"{BTCPP_DISTRIBUTION} is not installed")
    factory = bt.BehaviorTreeFactory()
    try:
        register_dummy_leaves(factory, bt, registry)
    except RuntimeError as exc:  # a leaf ID that BT.CPP defines itself
        return f"our leaves cannot be registered in BehaviorTree.CPP: {exc}"
    try:
        factory.create_tree_from_text(btcpp_document(root, registry))
    except RuntimeError as exc:  # BT.CPP's exceptions arrive as RuntimeError
        return str(exc).strip()
    return None
