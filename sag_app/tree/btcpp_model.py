"""The ``<TreeNodesModel>`` of our leaves (``sag tree --format btcpp-model``), for Groot2.

Groot2 opens a BehaviorTree.CPP v4 file with custom nodes only when it knows their IDs and
ports; this writes them from the :class:`~sag_app.tree.registry.Registry`, so the model never
drifts from the code.
"""

from __future__ import annotations

import enum
import xml.etree.ElementTree as ET

from sag_app.tree.ports import Port, PortDirection
from sag_app.tree.registry import Registry

PORT_TAG = {
    PortDirection.IN: "input_port",
    PortDirection.OUT: "output_port",
    PortDirection.INOUT: "inout_port",
}
CPP_TYPE = {float: "double", int: "int", bool: "bool", str: "std::string"}


def port_type(port: Port) -> str:
    """A BehaviorTree.CPP type name for a port (enums and classes by their Python name)."""
    if port.type in CPP_TYPE:
        return CPP_TYPE[port.type]
    return port.type.__name__


def _default_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, enum.Enum):
        return str(value.value)
    return str(value)


def port_element(port: Port) -> ET.Element:
    """``<input_port name=… type=… [default=…]>description</input_port>``."""
    el = ET.Element(PORT_TAG[port.direction], name=port.name, type=port_type(port))
    if not port.required:
        el.set("default", _default_text(port.default))
    el.text = port.description or None
    return el


def nodes_model(registry: Registry) -> str:
    """The XML document ``<root BTCPP_format="4"><TreeNodesModel>…`` of every registered leaf."""
    root = ET.Element("root", BTCPP_format="4")
    model = ET.SubElement(root, "TreeNodesModel")
    for node_id in registry.ids:
        spec = registry.spec(node_id)
        node = ET.SubElement(model, spec.kind.value, ID=node_id)
        if spec.description:
            node.set("description", spec.description)
        node.extend(port_element(p) for p in spec.ports.values())
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"
