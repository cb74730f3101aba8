"""Fingerprints of a run's inputs, kept in ``replay.json`` and checked by ``sag replay``.

A record carries the sha256 of its canonical scenario record (the scenario table, seed and
overrides as sorted, compact JSON) and of every input file the run read: the MJCF files under
``models/`` and, for a mission, its tree XML. A replay refuses a record whose scenario record
or any of whose files no longer hash the same, naming what changed, instead of re-simulating
something else and calling it identical.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sag_app.errors import ConfigError, RecordMismatchError
from sag_app.resources import data_dir, data_key, data_path
from sag_app.scenario import Scenario, Task

RECORD_KEYS = ("scenario", "seed", "overrides")  # what the scenario fingerprint covers


def record_hash(record: Mapping[str, Any]) -> str:
    """sha256 of the canonical JSON of the record's :data:`RECORD_KEYS`."""
    canonical = {k: record.get(k) for k in RECORD_KEYS}
    text = json.dumps(canonical, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def input_files(scenario: Scenario) -> list[Path]:
    """The files a run of ``scenario`` reads: every MJCF under ``models/``, the mission tree."""
    files = sorted(data_dir("models").rglob("*.xml"))
    if scenario.task is Task.MISSION:
        files.append(data_path(scenario.mission.tree))
    return files


def file_hash(path: Path) -> str:
    """sha256 of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def fingerprints(record: Mapping[str, Any], scenario: Scenario) -> dict[str, Any]:
    """The ``fingerprints`` table of a replay record."""
    files = {data_key(p): file_hash(p) for p in input_files(scenario)}
    return {"scenario": record_hash(record), "files": files}


def verify(replay: Mapping[str, Any], source: Path) -> None:
    """Check a replay record against its own fingerprints.

    Raises:
        RecordMismatchError: no fingerprints, an edited scenario record or a changed file.
        ConfigError: a malformed ``fingerprints`` table.
    """
    table = replay.get("fingerprints")
    if table is None:
        raise RecordMismatchError(f"{source}: no 'fingerprints': the record cannot be verified")
    if not isinstance(table, dict) or not _is_str_map(table.get("files")):
        raise ConfigError(f"{source}: key 'fingerprints': expected scenario and files tables")
    if table.get("scenario") != record_hash(replay):
        raise RecordMismatchError(
            f"{source}: the scenario record does not match its fingerprint (edited after the run)"
        )
    for key, recorded in table["files"].items():
        _verify_file(key, recorded)


def _verify_file(key: str, recorded: str) -> None:
    path = data_path(key)
    try:
        now = file_hash(path)
    except OSError as exc:
        raise RecordMismatchError(
            f"{path}: the run read it, now unreadable ({exc.strerror})"
        ) from None
    if now != recorded:
        raise RecordMismatchError(f"{path}: changed since the run (sha256 {recorded[:12]}… then)")


def _is_str_map(value: Any) -> bool:
    return isinstance(value, dict) and all(isinstance(v, str) for v in value.values())
