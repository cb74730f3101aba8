"""The compiled kernels of the 1 kHz hot path: numba, with its cache, in one place.

The controller's scalar arithmetic (the trunk wrench, the force QP's closed form, eq. 6, the
swing trajectories, the wrist references, the 3 × 3 solves) runs as numba-compiled functions:
in Python every float operation and every numpy call on a 3-vector costs dispatch overhead that
dwarfs the arithmetic. The kernels keep the arithmetic as written: IEEE double operations in the
same order, no fast-math, no fused multiply-adds, the same libm calls, and Python's error model
(a division by zero raises), so a kernel gives the bits its expression gives on Python floats
(``tests/test_compiled.py`` checks every kernel against its own source run interpreted).

Compiled machine code is cached beside the sources (``__pycache__``, numba's cache) so that a
process pays for compilation once per machine; every process still pays numba's start-up (its
code generator, ~0.5 s, measured) at the first call of any kernel. :func:`start` makes that call
up front, so that the controller's constructor pays it and the first tick of a run does not.
``sag compile`` (:mod:`sag_app.precompile`, part of the install line) fills the cache ahead of
the first run; :func:`kernels` says which kernels a process has compiled or loaded.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

from numba import njit

__all__ = ["kernel", "kernels", "start"]

_F = TypeVar("_F", bound=Callable[..., Any])
_KERNELS: list[Any] = []  # every dispatcher made by kernel(), in import order


def kernel(fn: _F) -> _F:
    """``fn`` compiled on its first call for the argument types it gets (cached on disk)."""
    dispatcher = njit(cache=True)(fn)
    _KERNELS.append(dispatcher)
    return cast(_F, dispatcher)  # a dispatcher, called as ``fn`` is


def kernels() -> dict[str, int]:
    """``module.function`` of every kernel imported so far -> its compiled signatures."""
    return {f"{d.py_func.__module__}.{d.py_func.__qualname__}": len(d.signatures) for d in _KERNELS}


def start() -> None:
    """Start numba's code generator now (once per process; later calls cost nothing)."""
    _first(1.0)


@kernel
def _first(x: float) -> float:
    return x + 1.0
