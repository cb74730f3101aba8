"""MkDocs hooks: pages generated from the code, so that they cannot drift from it.

* ``scenarios/schema.md``: every scenario key, from the parameter dataclasses that
  :class:`sag_app.scenario.Scenario` composes (:func:`dataclasses.fields` walked recursively, with
  the default, range and ``doc`` that :func:`sag_app.config.param` records on each field).
* ``reference/...``: one mkdocstrings page per public module of ``sag_app`` found on disk, and
  one per package; the "API reference" entry of the nav lists them all. A module added to the
  package appears without any edit here.

The generators are plain functions (``tests/test_docs.py`` calls :func:`schema_markdown`).
"""

from __future__ import annotations

import dataclasses
import enum
import types
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "sag_app"
SCHEMA_URI = "scenarios/schema.md"
REFERENCE_DIR = "reference"
NAV_TITLE = "API reference"


# --- the scenario schema -------------------------------------------------------------------


def _unwrap(tp: Any) -> tuple[Any, bool]:
    """``X | None`` → ``(X, True)``; anything else → ``(tp, False)``."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return args[0], len(args) < len(typing.get_args(tp))
    return tp, False


def _table_of(tp: Any) -> tuple[type | None, bool]:
    """The dataclass a field holds, and whether it is an array of such tables."""
    tp, _ = _unwrap(tp)
    if dataclasses.is_dataclass(tp):
        return typing.cast(type, tp), False
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple and len(args) == 2 and args[1] is Ellipsis:
        if dataclasses.is_dataclass(args[0]):
            return typing.cast(type, args[0]), True
    return None, False


def _type_text(tp: Any) -> str:
    inner, optional = _unwrap(tp)
    origin, args = typing.get_origin(inner), typing.get_args(inner)
    if origin is typing.Literal:
        text = "one of " + ", ".join(f'`"{a}"`' for a in args)
    elif isinstance(inner, type) and issubclass(inner, enum.Enum):
        text = "one of " + ", ".join(f'`"{m.value}"`' for m in inner)
    elif origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            text = f"array of {_type_text(args[0])}"
        elif len(set(args)) == 1:
            text = f"array of {len(args)} {_type_text(args[0])}"
        else:
            text = "array [" + ", ".join(_type_text(a) for a in args) + "]"
    else:
        text = getattr(inner, "__name__", str(inner))
    return f"{text} or `none`" if optional else text


def _toml(value: Any) -> str:
    """A default as it would be written in TOML."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, enum.Enum):
        return _toml(value.value)
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return f"{value:.1f}"
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def _default(field: dataclasses.Field[Any]) -> Any:
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return dataclasses.MISSING


def _range_text(field: dataclasses.Field[Any]) -> str:
    lo, hi = field.metadata.get("lo"), field.metadata.get("hi")
    if lo is None and hi is None:
        return ""
    return f"[{'−∞' if lo is None else lo}, {'∞' if hi is None else hi}]"


def _cell(text: str) -> str:
    """Text for a table cell: pipes escaped, one line, no raw HTML (``<name>`` stays text)."""
    return text.replace("<", "&lt;").replace("|", "\\|").replace("\n", " ")


def scenario_tables() -> Iterator[tuple[str, type, bool]]:
    """``(dotted key, dataclass, is an array of tables)`` for every table of a scenario."""
    from sag_app.scenario import Scenario

    def walk(key: str, cls: type, array: bool) -> Iterator[tuple[str, type, bool]]:
        yield key, cls, array
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            sub, sub_array = _table_of(hints[f.name])
            if sub is not None:
                yield from walk(f"{key}.{f.name}".lstrip("."), sub, sub_array)

    yield from walk("", Scenario, False)


def scenario_keys() -> list[str]:
    """Every dotted key a scenario may set (tables included), in schema order."""
    keys = []
    for key, cls, _ in scenario_tables():
        keys += [f"{key}.{f.name}".lstrip(".") for f in dataclasses.fields(cls)]
    return keys


def anchor(key: str) -> str:
    """The HTML id of a table's section: ``key-world-stool``, ``key-top`` for the top level."""
    return "key-" + (key.replace(".", "-").replace("_", "-") or "top")


def _table_markdown(key: str, cls: type, array: bool) -> list[str]:
    title = "top level" if not key else (f"[[{key}]]" if array else f"[{key}]")
    doc = _cell((cls.__doc__ or "").strip().split("\n\n")[0])
    heading = f"## `{title}` {{ #{anchor(key)} }}" if key else f"## Top level {{ #{anchor(key)} }}"
    lines = [heading, "", f"`{cls.__name__}`: {doc}", ""]
    if array:
        lines += [f"An array of tables: each `[[{key}]]` entry has these keys.", ""]
    lines += ["| key | type | default | range | meaning |", "|---|---|---|---|---|"]
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        sub, sub_array = _table_of(hints[f.name])
        full = f"{key}.{f.name}".lstrip(".")
        if sub is not None:
            kind = "array of tables" if sub_array else "table"
            meaning = f"see [`{full}`](#{anchor(full)})"
            lines.append(f"| `{f.name}` | {kind} | | | {meaning} |")
            continue
        default = _default(f)
        shown = "" if default is dataclasses.MISSING else "`" + _toml(default) + "`"
        doc = _cell(f.metadata.get("doc", ""))
        if not f.metadata.get("finite", True):
            doc = f"{doc} (may be ±inf)".strip()
        lines.append(
            f"| `{f.name}` | {_cell(_type_text(hints[f.name]))} | {shown} "
            f"| {_range_text(f)} | {doc} |"
        )
    return [*lines, ""]


def schema_markdown() -> str:
    """The scenario schema page: one table per TOML table, every key with its validation."""
    lines = [
        "# Scenario schema",
        "",
        "Generated from the parameter dataclasses when the site is built (`docs/hooks.py`), so",
        "it is the code's own list. Every key has a default; ranges are inclusive and checked at",
        "load time, as are types and the choices of enumerations. An unknown key, a wrong type or",
        "a value out of range is an error naming the file and the dotted key (exit code 2).",
        "Numbers must be finite unless the row says otherwise. Any key can be overridden from",
        "the command line with its dotted name: `--set locomotion.trunk.kp_z=2500`.",
        "",
        "A key's dotted name is its table's name and the key, e.g. `camera.rate_hz`. Arrays of",
        "tables (`[[disturbances]]`, `[[base_schedule]]`, `[[world.people]]`,",
        "`[[world.obstacles]]`) are replaced whole by a scenario that `extends` another.",
        "",
    ]
    for key, cls, array in scenario_tables():
        lines += _table_markdown(key, cls, array)
    return "\n".join(lines)


# --- the API reference ---------------------------------------------------------------------


def public_modules(root: Path = ROOT / PACKAGE, package: str = PACKAGE) -> list[str]:
    """Dotted names of the package and every public module and subpackage under it, sorted.

    A module or package whose name starts with ``_`` is private and left out (with its
    children); ``__init__.py`` stands for its package.
    """
    names = [package]
    for path in sorted(root.iterdir()):
        if path.name.startswith("_") or path.name.startswith("."):
            continue
        if path.is_dir() and (path / "__init__.py").is_file():
            names += public_modules(path, f"{package}.{path.name}")
        elif path.suffix == ".py":
            names.append(f"{package}.{path.stem}")
    return names


def _is_package(name: str) -> bool:
    return (ROOT / name.replace(".", "/") / "__init__.py").is_file()


def reference_uri(name: str) -> str:
    """The page of a module: ``reference/sag_app/control/trunk.md``, a package's ``index.md``."""
    parts = name.split(".")
    if _is_package(name):
        return "/".join([REFERENCE_DIR, *parts, "index.md"])
    return "/".join([REFERENCE_DIR, *parts]) + ".md"


def reference_markdown(name: str) -> str:
    """A module's page: its docstring and public members, rendered by mkdocstrings."""
    lines = [f"# `{name}`", "", f"::: {name}"]
    if _is_package(name):
        children = [m for m in public_modules() if m.rpartition(".")[0] == name]
        lines += ["    options:", "      members: false", "", "Modules:", ""]
        for child in children:
            rel = Path(reference_uri(child)).relative_to(Path(reference_uri(name)).parent)
            lines.append(f"- [`{child}`]({rel.as_posix()})")
    return "\n".join(lines) + "\n"


def reference_index() -> str:
    lines = [
        "# API reference",
        "",
        "Generated from the docstrings of every public module of `sag_app` (the list is read",
        "from the package's files when the site is built; a module whose name starts with `_`",
        "is private). The Python entry points are [`sag_app.run` and `sag_app.bench`]"
        "(sag_app/api.md); the command line is `sag_app.cli`.",
        "",
    ]
    for name in public_modules():
        depth = name.count(".")
        rel = Path(reference_uri(name)).relative_to(REFERENCE_DIR).as_posix()
        lines.append(f"{'    ' * depth}- [`{name}`]({rel})")
    return "\n".join(lines) + "\n"


def reference_nav() -> list[Any]:
    """The nav of the reference: packages as sections, modules as pages."""

    def section(package: str) -> list[Any]:
        items: list[Any] = [reference_uri(package)]
        for name in public_modules():
            if name.rpartition(".")[0] != package:
                continue
            short = name.rpartition(".")[2]
            items.append({short: section(name) if _is_package(name) else reference_uri(name)})
        return items

    return [f"{REFERENCE_DIR}/index.md", {PACKAGE: section(PACKAGE)}]


def generated_pages() -> dict[str, str]:
    """Every generated page: ``{src_uri: Markdown}``."""
    pages = {SCHEMA_URI: schema_markdown(), f"{REFERENCE_DIR}/index.md": reference_index()}
    pages.update({reference_uri(name): reference_markdown(name) for name in public_modules()})
    return pages


# --- MkDocs events -------------------------------------------------------------------------


def on_config(config: Any) -> Any:
    """Replace the nav's "API reference" entry by the generated reference's pages."""
    nav = config.get("nav") or []
    for i, item in enumerate(nav):
        if isinstance(item, dict) and NAV_TITLE in item:
            nav[i] = {NAV_TITLE: reference_nav()}
    return config


def on_files(files: Any, config: Any) -> Any:
    """Add the generated pages to the site's files (nothing is written into ``docs/``)."""
    from mkdocs.structure.files import File

    for uri, text in generated_pages().items():
        files.append(File.generated(config, uri, content=text))
    return files
