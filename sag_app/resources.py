"""Where the shipped data lives: ``models/``, ``scenarios/`` and ``trees/``.

In a checkout (and an editable install) they are top-level directories of the repository, next
to the package; a built wheel carries them inside the package (``sag_app/models/`` …, mapped by
``[tool.setuptools.package-dir]`` in ``pyproject.toml``). Either way, a data path is found from
this file, never from the current directory.
"""

from __future__ import annotations

from pathlib import Path

from sag_app.errors import SagError

DATA_DIRS = ("models", "scenarios", "trees")
_PACKAGE = Path(__file__).resolve().parent


class MissingDataError(SagError):
    """A data directory is neither inside the package nor next to it (a broken install)."""

    exit_code = 3


def data_root() -> Path:
    """The directory holding ``models/``, ``scenarios/`` and ``trees/``.

    Raises:
        MissingDataError: neither the package nor its parent has ``models/robot.xml``.
    """
    for root in (_PACKAGE, _PACKAGE.parent):
        if (root / "models" / "robot.xml").is_file():
            return root
    raise MissingDataError(f"no models/robot.xml in {_PACKAGE} or {_PACKAGE.parent}")


def data_dir(name: str) -> Path:
    """One of :data:`DATA_DIRS` (``models``, ``scenarios``, ``trees``)."""
    if name not in DATA_DIRS:
        raise ValueError(f"{name!r} is not one of {DATA_DIRS}")
    return data_root() / name


def data_path(relative: str | Path) -> Path:
    """A path relative to :func:`data_root` (``trees/sag.xml``); an absolute path is kept."""
    path = Path(relative)
    return path if path.is_absolute() else data_root() / path


def data_key(path: Path) -> str:
    """``path`` relative to :func:`data_root` when it lies below it, else the absolute path."""
    resolved = path.resolve()
    try:
        return resolved.relative_to(data_root()).as_posix()
    except ValueError:
        return str(resolved)
