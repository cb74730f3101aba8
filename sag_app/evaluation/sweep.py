"""Sweep files: a committed ``sag bench`` plan (``sag bench --sweep benchmarks/sweeps/NAME.toml``).

A sweep file is TOML::

    scenario = "sag_bottle"     # a name from scenarios/ or a path (the command line may override)
    runs = 20                   # number of runs
    seed0 = 0                   # seed of run 0 and of the sampling
    description = "..."         # optional

    [set]                       # fixed overrides, like --set
    "camera.enabled" = false

    [vary]                      # KEY = [LO, HI], drawn uniformly per run, like --vary
    "world.robot_yaw" = [-3.14159, 3.14159]
    "world.stool.pos" = [[1.0, -1.0], [2.0, 1.0]]    # arrays: element-wise

    [polar."world.stool.pos"]   # an [x, y] key at a distance and bearing from a centre
    centre = [0.0, 0.0]         # [m], default the origin (where the robot starts)
    radius = [1.2, 4.0]         # distance, uniform in [LO, HI] [m]
    bearing = [-3.14159, 3.14159]   # [rad] from the world x axis, default all around

    [throw]                     # two people placed for a throw (sag_app/bench_throw.py)
    thrower = "alice"           # holds the bottle (world.bottle.held_by)
    catcher = "bob"             # world.throw.to
    radius = [2.0, 5.0]         # thrower's distance from the robot's start [m]
    bearing = [-0.7854, 0.7854] # thrower's bearing from the world x axis [rad]
    spacing = [2.4, 3.2]        # distance between the two people [m]
    hand_height = [1.05, 1.05]  # [m], default 1.05

    [room]                      # a random room (sag_app/evaluation/room_layout.py)
    kinds = ["bottle", "can"]   # the target's kind and colour drawn from these
    colours = ["blue"]
    radius = [1.2, 4.0]         # target's distance from the robot's start [m]
    bearing = [-3.14159, 3.14159]   # its bearing from the world x axis [rad]
    heading = [-3.14159, 3.14159]   # world.robot_yaw [rad]
    floor = 0.2                 # share of the runs with the target on the floor
    support_height = [0.05, 1.2]    # else its table's top [m]
    obstacles = [0, 4]          # boxes and cylinders between the robot and the target
    distractors = [0, 3]        # other objects on the table or the floor near the target
    same_colour = 0.333         # share of the runs with a distractor of the target's colour

    [random_faults]             # 1-3 faults per run (sag_app/evaluation/random_faults.py)
    kinds = ["torque_derate", "camera_blackout"]
    count = [1, 3]
    t_start_s = [5.0, 60.0]
    duration_s = [0.2, 3.0]

Keys may be quoted (``"world.robot_yaw"``) or dotted TOML tables; the samplers draw in the
order ``[vary]`` then ``[polar]`` then ``[throw]`` then ``[room]`` then ``[random_faults]``
then the command line's ``--vary``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sag_app.config import load_toml
from sag_app.errors import ConfigError
from sag_app.evaluation.bench import PolarVariation, Sampler, make_variation
from sag_app.evaluation.random_faults import random_faults
from sag_app.evaluation.room_layout import room_layout
from sag_app.evaluation.throw_metrics import ThrowLayout

TOP_KEYS = ("scenario", "runs", "seed0", "description", "set", "vary", "polar", "throw",
            "room", "random_faults")  # fmt: skip
POLAR_KEYS = ("centre", "radius", "bearing")
THROW_KEYS = ("thrower", "catcher", "radius", "bearing", "spacing", "hand_height")


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file."""

    scenario: str
    runs: int
    seed0: int
    samplers: tuple[Sampler, ...]
    overrides: tuple[str, ...]


def load_sweep(path: Path) -> Sweep:
    """Read and validate a sweep file.

    Raises:
        ConfigError: unreadable, bad TOML (with the line), an unknown key, a wrong type, or a
            bad range; the message names the file, the key and its line.
    """
    data = load_toml(path)
    text = path.read_text()
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; valid: {list(TOP_KEYS)}")
    samplers: list[Sampler] = [
        make_variation(key, *_bounds(path, text, f"vary.{key}", v), _where(path, text, key))
        for key, v in _leaves(_table(path, data, "vary"))
    ]
    polar = _table(path, data, "polar")
    samplers += [_polar(path, text, key, spec) for key, spec in _leaves(polar, polar=True)]
    overrides = tuple(f"{k}={_toml(v)}" for k, v in _leaves(_table(path, data, "set")))
    if "throw" in data:
        layout = _throw(path, text, _table(path, data, "throw"))
        samplers.append(layout)
        overrides = (*layout.overrides(), *overrides)
    if "room" in data:
        room = room_layout(_where(path, text, "room"), _table(path, data, "room"))
        samplers.append(room)
        overrides = (*room.overrides(), *overrides)
    if "random_faults" in data:
        table = _table(path, data, "random_faults")
        samplers.append(random_faults(_where(path, text, "random_faults"), table))
    return Sweep(
        scenario=_typed(path, data, "scenario", str, None),
        runs=_typed(path, data, "runs", int, 8),
        seed0=_typed(path, data, "seed0", int, 0),
        samplers=tuple(samplers),
        overrides=overrides,
    )


def _where(path: Path, text: str, key: str) -> str:
    line = _line_of(text, key)
    return f"{path}:{line}: {key}" if line else f"{path}: {key}"


def _line_of(text: str, key: str) -> int | None:
    """The line where ``key`` (quoted whole, or its last dotted part) is assigned or opened."""
    leaf = re.escape(key.rsplit(".", 1)[-1])
    pattern = re.compile(rf'^\s*\[?[^=#]*(?:"{re.escape(key)}"|\b{leaf}\b)[^=#]*(=|\])')
    for number, line in enumerate(text.splitlines(), start=1):
        if pattern.match(line):
            return number
    return None


def _table(path: Path, data: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: '{name}' must be a table, got {type(table).__name__}")
    return table


def _leaves(table: Mapping[str, Any], prefix: str = "", polar: bool = False) -> Iterator[Any]:
    """``(dotted key, value)`` of a nested table; a polar spec (has ``radius``) is a leaf."""
    for name, value in table.items():
        key = f"{prefix}{name}"
        if isinstance(value, dict) and not (polar and "radius" in value):
            yield from _leaves(value, f"{key}.", polar)
        else:
            yield key, value


def _bounds(path: Path, text: str, key: str, value: Any) -> tuple[Any, Any]:
    if not (isinstance(value, list) and len(value) == 2):
        raise ConfigError(f"{_where(path, text, key)}: expected [LO, HI], got {value!r}")
    return value[0], value[1]


def _polar(path: Path, text: str, key: str, spec: Any) -> PolarVariation:
    where = _where(path, text, key)
    if not isinstance(spec, dict) or "radius" not in spec:
        raise ConfigError(f"{where}: a polar entry is a table with radius = [LO, HI]")
    unknown = sorted(set(spec) - set(POLAR_KEYS))
    if unknown:
        raise ConfigError(f"{where}: unknown polar key(s) {unknown}; valid: {list(POLAR_KEYS)}")
    pairs = {
        name: _pair(where, name, spec.get(name, default))
        for name, default in (
            ("centre", [0.0, 0.0]),
            ("radius", None),
            ("bearing", [-math.pi, math.pi]),
        )  # fmt: skip
    }
    try:
        return PolarVariation(key, pairs["centre"], pairs["radius"], pairs["bearing"])
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _throw(path: Path, text: str, spec: Mapping[str, Any]) -> ThrowLayout:
    where = _where(path, text, "throw")
    unknown = sorted(set(spec) - set(THROW_KEYS))
    if unknown:
        raise ConfigError(f"{where}: unknown throw key(s) {unknown}; valid: {list(THROW_KEYS)}")
    names = {}
    for name in ("thrower", "catcher"):
        value = spec.get(name)
        if not isinstance(value, str):
            raise ConfigError(f"{where}: {name} must be a person's name (a string), got {value!r}")
        names[name] = value
    missing = [k for k in ("radius", "spacing") if k not in spec]
    if missing:
        raise ConfigError(f"{where}: required key(s) {missing} missing")
    pairs = {
        name: _pair(where, name, spec.get(name, default))
        for name, default in (
            ("radius", None),
            ("bearing", [-math.pi / 4.0, math.pi / 4.0]),
            ("spacing", None),
            ("hand_height", [1.05, 1.05]),
        )  # fmt: skip
    }
    try:
        return ThrowLayout(names["thrower"], names["catcher"], **pairs)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _pair(where: str, name: str, value: Any) -> tuple[float, float]:
    ok = isinstance(value, list) and len(value) == 2
    if not ok or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise ConfigError(f"{where}: {name} must be two numbers, got {value!r}")
    return float(value[0]), float(value[1])


def _typed(path: Path, data: Mapping[str, Any], key: str, tp: type, default: Any) -> Any:
    value = data.get(key, default)
    if value is None:
        raise ConfigError(f"{path}: '{key}' is required")
    if not isinstance(value, tp) or isinstance(value, bool):
        raise ConfigError(f"{path}: '{key}' must be {tp.__name__}, got {value!r}")
    return value


def _toml(value: Any) -> str:
    """A value as TOML text, the way ``--set`` parses it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)
