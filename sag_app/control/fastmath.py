"""Small helpers of the 1 kHz hot path: index views, 3 × 3 solves and clipping without overhead.

A numpy call on a 3- or 4-vector costs about a microsecond of dispatch whatever it computes, and
the ``np.linalg`` and ``np.clip`` wrappers several; at 1 kHz with a hundred such calls per tick
that overhead is the controller's cost. These helpers keep the arithmetic and drop the overhead:
contiguous joint indices become slices (views, no gather), and a symmetric 3 × 3 solve and
clipping are compiled kernels (:mod:`sag_app.compiled`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sag_app.compiled import kernel

__all__ = ["as_slice", "clip_into", "solve3", "solve3_sym", "solve_gram3"]

FloatArray = NDArray[np.float64]


def as_slice(index: NDArray[np.intp] | list[int] | tuple[int, ...]) -> slice | NDArray[np.intp]:
    """``index`` as a slice when it is one ascending contiguous run (indexing then gives a view,
    with the same values as the gather), else as a flat integer array."""
    flat = np.asarray(index, dtype=np.intp).ravel()
    if flat.size and np.array_equal(flat, np.arange(flat[0], flat[0] + flat.size)):
        return slice(int(flat[0]), int(flat[0]) + flat.size)
    return flat


@kernel
def solve3_sym(
    a: float, d: float, e: float, b: float, f: float, c: float, r0: float, r1: float, r2: float
) -> tuple[float, float, float]:
    """``A⁻¹ r`` for the symmetric ``A = [[a, d, e], [d, b, f], [e, f, c]]`` by its adjugate.

    Floats in and out: at this size the adjugate on scalars costs a fraction of one
    ``np.linalg.solve`` call (whose wrapper dominates). Compiled (numba): called from Python, or
    from the other compiled kernels of the hot path; IEEE double arithmetic in the written order,
    no fused multiply-adds, so it gives the bits the same expression gives on Python floats.
    ``A`` must be well conditioned (the callers add a regularisation to the diagonal).
    """
    c00, c01, c02 = b * c - f * f, e * f - d * c, d * f - e * b
    c11, c12, c22 = a * c - e * e, d * e - a * f, a * b - d * d
    inv_det = 1.0 / (a * c00 + d * c01 + e * c02)
    return (
        (c00 * r0 + c01 * r1 + c02 * r2) * inv_det,
        (c01 * r0 + c11 * r1 + c12 * r2) * inv_det,
        (c02 * r0 + c12 * r1 + c22 * r2) * inv_det,
    )


@kernel
def solve_gram3(
    A: FloatArray, r0: float, r1: float, r2: float, reg: float
) -> tuple[float, float, float]:
    """``(A Aᵀ + reg I)⁻¹ r`` for a 3-row ``A`` (3, n): the damped normal equations that the
    Shelbow's null-space projector and the compensation's least squares both solve, by
    :func:`solve3_sym` (compiled). Each Gram entry is summed over the columns in order, from the
    first product on, as the written-out sums ``a0 b0 + a1 b1 + ...`` were."""
    a, b, c = A[0, 0], A[1, 0], A[2, 0]
    g00, g01, g02, g11, g12, g22 = a * a, a * b, a * c, b * b, b * c, c * c
    for k in range(1, A.shape[1]):
        a, b, c = A[0, k], A[1, k], A[2, k]
        g00, g01, g02 = g00 + a * a, g01 + a * b, g02 + a * c
        g11, g12, g22 = g11 + b * b, g12 + b * c, g22 + c * c
    return solve3_sym(g00 + reg, g01, g02, g11 + reg, g12, g22 + reg, r0, r1, r2)


def solve3(A: FloatArray, b: FloatArray, reg: float) -> FloatArray:
    """``(A + reg I)⁻¹ b`` (3,) for a symmetric 3 × 3 array ``A``: :func:`solve3_sym` on its
    upper triangle."""
    (a, d, e), (_, b_, f), (_, _, c) = A.tolist()
    r0, r1, r2 = b.tolist()
    return np.array(solve3_sym(a + reg, d, e, b_ + reg, f, c + reg, r0, r1, r2))


def clip_into(x: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """``x`` clipped to ``[lo, hi]`` in place (the same result as ``np.clip``, NaN kept)."""
    _clip_kernel(x, lo, hi)
    return x


@kernel
def _clip_kernel(x: FloatArray, lo: FloatArray, hi: FloatArray) -> None:
    for k in range(x.shape[0]):
        x[k] = max(min(x[k], hi[k]), lo[k])  # a NaN stays (min and max return their first)
