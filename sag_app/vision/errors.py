"""Errors of the vision package."""

from sag_app.errors import SagError


class IbvsError(SagError):
    """IBVS was given something it cannot servo on (no target, non-positive depth, NaN rates)."""
