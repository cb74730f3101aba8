"""A run's outputs as one transaction: staged beside the output directory, published at the end.

A run writes ``metrics.json``, ``replay.json``, ``run.rrd`` and its plots into a staging
directory ``.<name>.staging-XXXX`` next to its output directory. Only when it has finished (or
been interrupted) are they moved into place, ``metrics.json`` (with the state hash) last; the
files of an earlier run that this one did not write again are removed at that point, so the
directory never mixes two runs. Until then an earlier run's files are not touched. The staging
directory is removed on every exit path.
"""

from __future__ import annotations

import contextlib
import json
import logging
import shutil
import signal
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sag_app.errors import ConfigError
from sag_app.signals import STOP_SIGNALS, handled

log = logging.getLogger(__name__)

#: what a run writes; the last is the commit point (it carries the state hash)
VIDEO = "video.mp4"  # with --video (its snapshots.png is one of the plots)
RUN_FILES = ("replay.json", "run.rrd", VIDEO, "metrics.json")
PLOT_GLOB = "*.png"  # a task's plots


def check_writable(out: Path) -> None:
    """Fail before the simulation if ``out`` cannot take a run's outputs.

    Creates ``out`` (and its parents) when missing and writes and removes a probe file in it.

    Raises:
        ConfigError: ``out`` is a file, lies under a file, or is not writable.
    """
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise ConfigError(f"--out {out}: not a writable directory ({exc.strerror})") from None


@contextlib.contextmanager
def staging_dir(out: Path) -> Iterator[Path]:
    """A fresh directory beside ``out`` (same file system: moves are renames), removed at exit.

    Raises:
        ConfigError: ``out`` is not writable (see :func:`check_writable`).
    """
    check_writable(out)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.staging-", dir=out.parent))
    except OSError:  # the parent is read-only: stage inside the output directory instead
        staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    try:
        yield staging
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def publish(staging: Path, out: Path) -> list[str]:
    """Move a finished run's files from ``staging`` into ``out``; return their names.

    ``out``'s old ``metrics.json`` goes first (a crash part-way leaves no stale hash beside new
    files) and the new one comes last; old run files and plots not written again are removed.
    """
    new = sorted(p.name for p in staging.iterdir() if p.is_file())
    with _signals_deferred():
        (out / "metrics.json").unlink(missing_ok=True)
        for stale in _run_files(out):
            if stale.name not in new:
                stale.unlink(missing_ok=True)
        for name in sorted(new, key=lambda n: n == RUN_FILES[-1]):
            shutil.move(staging / name, out / name)  # a rename; a copy across file systems
    log.debug("published %s into %s", ", ".join(new), out)
    return new


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while files move; re-raise the first when the block ends."""
    caught: list[int] = []
    try:
        with handled(STOP_SIGNALS, lambda n, _f: caught.append(n)):
            yield
    finally:
        if caught:
            signal.raise_signal(caught[0])


def _run_files(out: Path) -> list[Path]:
    return [out / n for n in RUN_FILES if (out / n).exists()] + sorted(out.glob(PLOT_GLOB))


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write JSON atomically (temp file + rename)."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2, sort_keys=False) + "\n")
    tmp.replace(path)
