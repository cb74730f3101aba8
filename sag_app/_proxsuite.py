"""Load proxsuite's portable (SSE2) build instead of the AVX2/AVX-512 one it would pick.

proxsuite ships three builds of its bindings and imports the widest the CPU supports. The
AVX-512 build runs Eigen kernels whose 64-byte vector loops split differently depending on
where each heap buffer starts, while Eigen only guarantees 16-byte alignment; the rounding of
every solve then depends on the process's heap layout. Measured on this project's 12-variable
ground-force QP: the same `walk` scenario run three times in one process ended 3e-14 apart
with the AVX-512 build and bit-identical with the portable build, which is no slower at this
size. Lockstep replays need the latter, so :func:`select_portable_build` must run before
anything imports proxsuite (``sag_app/__init__`` calls it).
"""

from __future__ import annotations

import sys
import types

_PROBE = "proxsuite.instructionset"


def select_portable_build() -> None:
    """Make proxsuite's loader see a CPU without AVX2/AVX-512 (no effect once it is loaded).

    proxsuite's ``__init__`` asks ``proxsuite.instructionset`` which builds the CPU can run; a
    module already present in ``sys.modules`` under that name answers instead of the compiled
    probe. It is removed again once proxsuite has chosen.
    """
    if "proxsuite" in sys.modules:
        return
    probe = types.ModuleType(_PROBE)
    probe.has_AVX512F = _false  # type: ignore[attr-defined]
    probe.has_AVX2 = _false  # type: ignore[attr-defined]
    sys.modules[_PROBE] = probe
    try:
        import proxsuite  # noqa: F401
    finally:
        if sys.modules.get(_PROBE) is probe:
            del sys.modules[_PROBE]


def loaded_build() -> str:
    """Name of the proxsuite bindings module in use, e.g. ``proxsuite.proxsuite_pywrap``."""
    import proxsuite

    return str(proxsuite.proxqp.__name__.rsplit(".", 1)[0])


def _false() -> bool:
    return False
