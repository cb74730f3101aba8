"""Names that scenarios give MuJoCo elements (people, obstacles), and their clashes.

A scenario's person or obstacle names the bodies and geoms the world builder adds
(``<name>``, ``<name>_hand``, ...), so a name must be an identifier and must not shadow an
element of the model files or another scenario name.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable
from xml.etree import ElementTree

from sag_app.resources import data_dir

#: a person's or obstacle's name: it prefixes MuJoCo element names (<name>, <name>_hand, ...)
ELEMENT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")

#: MuJoCo model files whose element names a person's must not shadow (person.xml is renamed)
_NAMED_MODEL_FILES = ("robot.xml", "scene.xml", "props/bottle.xml", "props/stool.xml")

_PROP_NAMES = ("world", "stool2")  # names the world builder itself uses


@functools.cache
def model_element_names() -> frozenset[str]:
    """Every ``name`` attribute of the robot, scene and prop files (our own trusted MJCF)."""
    names: set[str] = set(_PROP_NAMES)
    for rel in _NAMED_MODEL_FILES:
        root = ElementTree.parse(data_dir("models") / rel).getroot()
        names.update(e.attrib["name"] for e in root.iter() if "name" in e.attrib)
    return frozenset(names)


def name_collision(name: str, others: Iterable[str]) -> str | None:
    """The first of ``others`` that ``name``'s elements would clash with (equal or ``name_…``)."""
    return next((o for o in sorted(others) if o == name or o.startswith(f"{name}_")), None)


def name_error(name: str, owner: str) -> str | None:
    """Why ``name`` cannot name the elements of ``owner`` ("a person"): not an identifier, or it
    shadows an element of the model; None when it can."""
    if not ELEMENT_NAME.fullmatch(name):
        return f"name {name!r}: {owner}'s name is a letter, then letters, digits or _"
    clash = name_collision(name, model_element_names())
    if clash is not None:
        return f"name {name!r} collides with the model's element {clash!r}"
    return None
