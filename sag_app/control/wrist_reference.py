"""Integration of the IBVS wrist joint rates into joint references (second line of eq. 13)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sag_app.compiled import kernel
from sag_app.errors import ConfigError, IbvsError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class WristLimits:
    """Joint limits of the wrist references.

    Attributes:
        q_min: lower position limits [rad] (n,); ``-inf`` for a continuous joint.
        q_max: upper position limits [rad] (n,); ``+inf`` for a continuous joint.
        margin: the references stay this far inside finite limits [rad].
        max_rate: bound on |q̇_d| per joint [rad/s] (Kinova small actuators: 1.22 rad/s).
    """

    q_min: Sequence[float]
    q_max: Sequence[float]
    margin: float = 0.05
    max_rate: float = 1.2218

    def __post_init__(self) -> None:
        if len(self.q_min) != len(self.q_max) or len(self.q_min) == 0:
            raise ConfigError(f"q_min {self.q_min} and q_max {self.q_max} must match, non-empty")
        if self.margin < 0.0 or not self.max_rate > 0.0:
            raise ConfigError(f"need margin >= 0, max_rate > 0, got {self.margin}, {self.max_rate}")
        for lo, hi in zip(self.q_min, self.q_max, strict=True):
            if math.isfinite(lo) and math.isfinite(hi) and hi - lo <= 2.0 * self.margin:
                raise ConfigError(f"range [{lo}, {hi}] is narrower than twice the margin")


class WristReferenceIntegrator:
    """``q_d(t) = q_d(0) + ∫ q̇_d dt`` (eq. 13) with rate limiting and joint-limit clamping.

    Each :meth:`step` clips the commanded rate to ``±max_rate``, integrates (explicit Euler),
    clamps the reference into ``[q_min + margin, q_max - margin]`` (clamping the state itself
    is the anti-windup) and stores the rate actually applied, ``(q_d(k+1) - q_d(k)) / dt``,
    which is the ``q̇_d`` to feed the joint impedance of eq. 8 (zero at a limit).

    No allocation per step. :attr:`q_d` and :attr:`qdot_d` are read-only views that change
    at the next :meth:`step` / :meth:`reset`: copy them to keep a value.

    Args:
        limits: joint limits and rate bound.
        q0: initial reference [rad] (n,), clamped into the limits.
    """

    def __init__(self, limits: WristLimits, q0: ArrayLike) -> None:
        self.limits = limits
        lo = np.asarray(limits.q_min, dtype=np.float64)
        hi = np.asarray(limits.q_max, dtype=np.float64)
        self._lo = np.where(np.isfinite(lo), lo + limits.margin, -np.inf)
        self._hi = np.where(np.isfinite(hi), hi - limits.margin, np.inf)
        n = lo.shape[0]
        self._q = np.zeros(n)
        self._qdot = np.zeros(n)
        self._q_view = self._q.view()
        self._q_view.flags.writeable = False
        self._qdot_view = self._qdot.view()
        self._qdot_view.flags.writeable = False
        self.reset(q0)

    @property
    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """The references' range ``(lo, hi)`` [rad] (n,) each, the margin inside the limits."""
        return self._lo, self._hi

    @property
    def q_d(self) -> FloatArray:
        """Current joint reference [rad] (n,), read-only view."""
        return self._q_view

    @property
    def qdot_d(self) -> FloatArray:
        """Rate applied in the last step [rad/s] (n,), read-only view."""
        return self._qdot_view

    def reset(self, q: ArrayLike) -> None:
        """Restart the integral at ``q`` [rad] (n,) (clamped into the limits), zero rate."""
        q_arr = np.asarray(q, dtype=np.float64)
        if q_arr.shape != self._q.shape or not np.all(np.isfinite(q_arr)):
            raise IbvsError(f"reset needs {self._q.shape[0]} finite joint values, got {q!r}")
        np.clip(q_arr, self._lo, self._hi, out=self._q)
        self._qdot.fill(0.0)

    def step(self, qdot: FloatArray, dt: float) -> FloatArray:
        """Integrate the commanded rate ``qdot`` [rad/s] (n,) over ``dt`` [s]; returns :attr:`q_d`.

        Raises:
            IbvsError: non-finite rate or non-positive ``dt`` (the reference is left unchanged).
        """
        if not (dt > 0.0 and _step_kernel(qdot, dt, self._lo, self._hi, self.limits.max_rate,
                                          self._q, self._qdot)):  # fmt: skip
            raise IbvsError(f"bad wrist rate step: dt={dt}, qdot={qdot}")
        return self._q_view


@kernel
def _step_kernel(
    qdot: FloatArray, dt: float, lo: FloatArray, hi: FloatArray, max_rate: float,
    q: FloatArray, rate: FloatArray,
) -> bool:  # fmt: skip
    """:meth:`WristReferenceIntegrator.step`, compiled (numba): each joint's Euler step with
    its rate clipped to ``±max_rate`` and the result clamped into ``[lo, hi]``, written into
    ``q``, and the rate applied into ``rate``. False, and nothing written, if a rate is not
    finite."""
    total = 0.0
    for k in range(qdot.shape[0]):
        total += qdot[k]
    if not math.isfinite(total):  # NaN or inf if any entry is
        return False
    for k in range(qdot.shape[0]):
        q_old = q[k]
        step = max(min(qdot[k], max_rate), -max_rate) * dt
        q[k] = max(min(q_old + step, hi[k]), lo[k])
        rate[k] = (q[k] - q_old) / dt
    return True


@kernel
def bounded_rate_kernel(
    A: FloatArray, qdot: FloatArray, q: FloatArray, lo: FloatArray, hi: FloatArray,
    max_rate: float, weights: FloatArray, damping: float, work: FloatArray, free: NDArray[np.intp],
    out: FloatArray,
) -> None:  # fmt: skip
    """The three wrist rates within their bound whose feature motion is nearest the command's.

    ``out = argmin (q̇ − q̇_c)ᵀ Aᵀ W² A (q̇ − q̇_c) + μ² |q̇ − q̇_p|²`` subject to
    ``|q̇_k| ≤ max_rate`` (and ``q̇_k ≥ 0`` at a lower limit, ``≤ 0`` at an upper one), with
    ``A`` the 3 × 3 feature Jacobian of the wrist joints (rows x, y, roll), ``W =
    diag(weights)``, ``q̇_p`` the command clipped joint by joint and ``μ = damping``: where the
    bound cuts the command, the rows of larger weight keep their commanded motion first, and
    near a singular ``A`` the damping holds the answer near the clipped command. Exact: every
    pattern of free and bound joints is tried (26 besides the command's own), the free ones
    solving their rows of the normal equations, and the feasible one of least cost is kept. A
    command within the bound is returned as it is. Compiled (numba); no allocation: ``work``
    (9, 3) floats and ``free`` (3,) indices are the caller's scratch, and ``out`` may be
    ``qdot`` itself (it is read before ``out`` is written)."""
    w0, w1, w2 = weights[0] * weights[0], weights[1] * weights[1], weights[2] * weights[2]
    H, g, lb, ub = work[0:3], work[3], work[4], work[5]
    x, best_x, rhs = work[6], work[7], work[8]
    inside = True
    for k in range(3):
        lb[k] = 0.0 if q[k] <= lo[k] else -max_rate
        ub[k] = 0.0 if q[k] >= hi[k] else max_rate
        inside = inside and lb[k] <= qdot[k] <= ub[k]
    for k in range(3):
        out[k] = qdot[k]
    if inside:
        return
    # cost = xᵀ H x − 2 gᵀ x + const, H = Aᵀ W² A + μ² I, g = Aᵀ W² A q̇_c + μ² q̇_p
    mu2 = damping * damping
    for i in range(3):
        for j in range(3):
            H[i, j] = w0 * A[0, i] * A[0, j] + w1 * A[1, i] * A[1, j] + w2 * A[2, i] * A[2, j]
    for i in range(3):
        g[i] = H[i, 0] * qdot[0] + H[i, 1] * qdot[1] + H[i, 2] * qdot[2]
        g[i] += mu2 * min(max(qdot[i], lb[i]), ub[i])
        H[i, i] += mu2
    best = math.inf
    for code in range(1, 27):  # code 0, all three free, is the command itself: outside
        n_free, c = 0, code
        for k in range(3):
            digit, c = c % 3, c // 3
            if digit == 0:
                free[n_free] = k
                n_free += 1
                x[k] = 0.0
            else:
                x[k] = lb[k] if digit == 1 else ub[k]
        # the free joints: H_FF x_F = g_F − H_FC x_C (x_F is still 0 in x)
        for a in range(n_free):
            i = free[a]
            rhs[a] = g[i] - (H[i, 0] * x[0] + H[i, 1] * x[1] + H[i, 2] * x[2])
        if n_free == 1:
            i = free[0]
            if not H[i, i] > 1e-12:
                continue
            x[i] = rhs[0] / H[i, i]
        elif n_free == 2:
            i, j = free[0], free[1]
            det = H[i, i] * H[j, j] - H[i, j] * H[j, i]
            if not det > 1e-12 * (H[i, i] * H[j, j] + 1e-300):
                continue
            x[i] = (rhs[0] * H[j, j] - H[i, j] * rhs[1]) / det
            x[j] = (H[i, i] * rhs[1] - H[j, i] * rhs[0]) / det
        feasible = True
        for a in range(n_free):
            k = free[a]
            feasible = feasible and lb[k] - 1e-12 <= x[k] <= ub[k] + 1e-12
        if not feasible:
            continue
        cost = 0.0
        for i in range(3):
            cost += x[i] * (H[i, 0] * x[0] + H[i, 1] * x[1] + H[i, 2] * x[2] - 2.0 * g[i])
        if cost < best:
            best = cost
            for k in range(3):
                best_x[k] = x[k]
    if best < math.inf:
        for k in range(3):
            out[k] = min(max(best_x[k], lb[k]), ub[k])
