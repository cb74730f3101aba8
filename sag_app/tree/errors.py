"""Errors of the behaviour-tree package: bad tree XML, always located as ``FILE:LINE``."""

from __future__ import annotations

from sag_app.errors import ConfigError


class TreeError(ConfigError):
    """A tree file is malformed or uses a node, port or value that is not valid.

    The message reads ``FILE:LINE: what is wrong; what is valid`` so that editors and
    terminals can jump to the offending element.
    """

    def __init__(self, source: str, line: int, message: str) -> None:
        super().__init__(f"{source}:{line}: {message}")
        self.source = source
        self.line = line
        self.detail = message
