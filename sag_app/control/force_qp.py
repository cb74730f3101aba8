"""Ground-reaction-force distribution by a QP (paper eq. 2).

The decision variable is always the stacked force of the four feet ``F = [F_FL, F_FR, F_RL,
F_RR]`` (12,) in the world-aligned frame, so the problem structure never changes and the solver
can be warm-started from the previous tick; a swing foot is switched off by the box bounds
``0 <= F_i <= 0``. The cost is

    ||A F - W||²_Q + ||F||²_R,   A = [[I, I, I, I], [[p_1]x, ..., [p_4]x]]   (eq. 2)

with ``p_i`` the foot position relative to the point about which the wrench ``W`` is expressed
(the base origin). The constraints (``d_lo <= C F <= d_hi`` of eq. 2) are the friction pyramid
``|f_x|, |f_y| <= mu f_z`` of every foot (flat ground, normal = world z) and the normal-force
bounds ``f_min <= f_z <= f_max`` of the stance feet (as box bounds).

The cost is strictly convex, so the QP has one solution. When the unconstrained minimiser over
the stance feet already meets every constraint it *is* that solution (the KKT conditions hold
with zero multipliers), and it has a closed form (push-through identity, ``A_s`` the stance
feet's columns of A)::

    F_s = A_sᵀ (A_s A_sᵀ + r Q⁻¹)⁻¹ W

a 6 × 6 system whose blocks are sums over the stance feet (``k I``, ``[Σ p_i]x`` and
``Σ |p_i|² I − p_i p_iᵀ``), solved by its 3 × 3 Schur complement on Python floats. With
``unconstrained_first`` (the default) :meth:`ForceQP.solve` takes it whenever it is feasible
(about 99.6 % of the ticks of ``sag_bottle``, measured) and calls proxsuite only when a
constraint is active; the optimum is then exact rather than within the solver's ``eps_abs``.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import proxsuite
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.control.fastmath import solve3_sym
from sag_app.control.locomotion_params import ForceQPParams

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_log = logging.getLogger(__name__)
_PROXQP = proxsuite.proxqp
_SOLVED = _PROXQP.PROXQP_SOLVED
_N = 12  # 4 feet x 3 force components
_N_IN = 16  # 4 feet x 4 pyramid faces
_NO_STANCE = np.zeros(4, dtype=bool).tobytes()
_ALL_STANCE = np.ones(4, dtype=bool).tobytes()

# entries of the 3x3 skew matrix [p]x: (row, col, component of p, sign)
_SKEW_R = np.array([0, 0, 1, 1, 2, 2])
_SKEW_C = np.array([1, 2, 0, 2, 0, 1])
_SKEW_K = np.array([2, 1, 2, 0, 1, 0])
_SKEW_S = np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0])
_A_ROWS = np.tile(_SKEW_R, 4) + 3
_A_COLS = np.repeat(np.arange(4) * 3, 6) + np.tile(_SKEW_C, 4)
_A_FLAT = _A_ROWS * _N + _A_COLS  # flat indices of the skew entries in A (6, 12)
_P_FLAT = np.repeat(np.arange(4) * 3, 6) + np.tile(_SKEW_K, 4)  # matching flat indices in p
_SIGNS = np.tile(_SKEW_S, 4)


def _skew_rows_map() -> FloatArray:
    """``T`` (36, 12): the torque rows of A, ``A[3:6].ravel() = T p.ravel()`` (signed selection)."""
    t = np.zeros((3 * _N, _N))
    t[_A_FLAT - 3 * _N, _P_FLAT] = _SIGNS
    return t


_SKEW_ROWS = _skew_rows_map()


def aligned_zeros(shape: tuple[int, ...], alignment: int = 64) -> FloatArray:
    """A C-contiguous float64 array of zeros whose data starts on an ``alignment`` boundary.

    proxsuite reads numpy inputs in place with vectorised Eigen code whose loops split where the
    data's alignment dictates: the same H and g at another 8-byte offset gave solutions differing
    by ~4e-16 (measured), which chaos turns into different trajectories. With aligned inputs and
    proxsuite's portable build (see :mod:`sag_app._proxsuite`) every solve is bit-identical.
    """
    n = int(np.prod(shape))
    buf = np.zeros(n + alignment // 8)
    start = (-buf.ctypes.data % alignment) // 8
    out: FloatArray = buf[start : start + n].reshape(shape)
    return out


def aligned_copy(x: FloatArray) -> FloatArray:
    """``x`` copied into an aligned buffer (see :func:`aligned_zeros`)."""
    out = aligned_zeros(x.shape)
    out[...] = x
    return out


def friction_pyramid(mu: float) -> FloatArray:
    """Inequality matrix C (16, 12) such that ``C F <= 0`` is the friction pyramid of each foot.

    Rows per foot: ``f_x - mu f_z``, ``-f_x - mu f_z``, ``f_y - mu f_z``, ``-f_y - mu f_z``.
    """
    face = np.array([[1.0, 0.0, -mu], [-1.0, 0.0, -mu], [0.0, 1.0, -mu], [0.0, -1.0, -mu]])
    return np.kron(np.eye(4), face)


def wrench_map(
    p_feet: FloatArray, out: FloatArray | None = None, scratch: FloatArray | None = None
) -> FloatArray:
    """The map A (6, 12) from foot forces to the wrench about the reference point (eq. 2).

    Args:
        p_feet: (4, 3) foot positions relative to the reference point, world-aligned [m].
        out: optional (6, 12) C-contiguous array to fill (its top rows must already hold
            [I I I I]); only the skew entries are written.
        scratch: optional (24,) buffer for the skew values (no allocation when given).
    """
    if out is None:
        out = np.zeros((6, _N))
        out[0:3] = np.tile(np.eye(3), 4)
    out.put(_A_FLAT, np.multiply(p_feet.take(_P_FLAT), _SIGNS, out=scratch))
    return out


class ForceQP:
    """Warm-started proxsuite dense QP distributing a desired base wrench to the stance feet.

    Attributes:
        failures: number of solves that did not converge (status not solved, or non-finite
            result), also not when retried cold, and used the fallback instead.
        cold_retries: number of warm-started solves that failed and were solved again cold.
        last_status: proxsuite status of the last solve.
        closed_form: number of solves answered by the feasible unconstrained optimum.
    """

    def __init__(self, params: ForceQPParams) -> None:
        """Set up the solver with the constant friction constraints.

        Args:
            params: friction coefficient, normal-force bounds, weights, tolerances.
        """
        self.params = params
        self.failures = 0
        self.cold_retries = 0
        self.closed_form = 0
        self.last_status = _PROXQP.PROXQP_NOT_RUN
        qf, qt, r = params.q_force, params.q_torque, params.r_reg
        self._reg = np.array([r / w for w in qf + qt])  # r Q⁻¹: force rows, then torque rows
        # the regularisation ||F||²_R is folded into the least squares as extra rows sqrt(r) I
        self._q = np.array(params.q_force + params.q_torque + (1.0,) * _N)[:, None]
        self._A = np.zeros((6 + _N, _N))
        self._A[0:3] = np.tile(np.eye(3), 4)
        self._A[6:] = np.sqrt(params.r_reg) * np.eye(_N)
        self._QA = np.zeros((6 + _N, _N))
        self._A6_T = self._A[:6].T  # a view: the wrench rows, transposed
        self._neg_q6 = -self._q[:6, 0]
        self._qw = np.zeros(6)
        self._torque_rows = self._A[3:6].reshape(3 * _N)  # a view: the [p_i]x blocks
        self._H = aligned_zeros((_N, _N))
        self._g = aligned_zeros((_N,))
        self._lo = aligned_zeros((_N,))
        self._hi = aligned_zeros((_N,))
        self._F = np.zeros((4, 3))
        self._F_flat = self._F.reshape(_N)
        self._A_T = self._A.T
        self._bounds_key = b""  # stance.tobytes() of the set the box bounds encode
        self._use_solver(self._make_solver())

    def _use_solver(self, qp: object) -> None:
        """Solve with ``qp`` from now on; its result buffers are read through held views."""
        self._qp = qp
        results = qp.results  # type: ignore[attr-defined]
        self._info, self._x = results.info, results.x  # proxsuite updates them in place

    def _make_solver(self) -> object:
        qp = _PROXQP.dense.QP(_N, 0, _N_IN, True)
        qp.settings.eps_abs = self.params.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.params.max_iter
        qp.settings.verbose = False
        # the default 1e-4 flags feasible problems as infeasible after a stance switch when
        # warm-started with the previous duals (measured); forces are O(1e3) N
        qp.settings.eps_primal_inf = 1e-12
        qp.settings.eps_dual_inf = 1e-12
        c = aligned_copy(friction_pyramid(self.params.mu))
        lower = aligned_copy(np.full(_N_IN, -np.inf))
        upper = aligned_zeros((_N_IN,))
        self._set_bounds(np.ones(4, dtype=bool))
        # a fixed start-up problem (identity cost, zero gradient), whatever the buffers hold:
        # on a rebuild after a failure self._H/_g still hold the last, failed cost
        h0, g0 = aligned_copy(np.eye(_N)), aligned_zeros((_N,))
        qp.init(h0, g0, None, None, c, lower, upper, self._lo, self._hi)
        # one cold solve first, so that the first warm start starts from a defined result
        # rather than from whatever the fresh results buffer holds
        qp.settings.initial_guess = _PROXQP.InitialGuess.NO_INITIAL_GUESS
        qp.solve()
        qp.settings.initial_guess = _PROXQP.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        return qp

    def _set_bounds(self, stance: BoolArray) -> None:
        self._bounds_key = stance.astype(bool).tobytes()
        p = self.params
        lim = p.mu * p.f_max
        s = stance.astype(np.float64)[:, None]
        self._lo.reshape(4, 3)[:] = s * np.array([-lim, -lim, p.f_min])
        self._hi.reshape(4, 3)[:] = s * np.array([lim, lim, p.f_max])

    @property
    def regularisation(self) -> FloatArray:
        """``r Q⁻¹`` (6,): the closed form's regularisation, force rows then torque rows."""
        return self._reg

    @property
    def forces(self) -> FloatArray:
        """The (4, 3) buffer :meth:`solve` returns (the last solution)."""
        return self._F

    def solve(
        self, wrench: FloatArray, p_feet: FloatArray, stance: BoolArray, closed_form: bool = True
    ) -> FloatArray:
        """Foot forces reproducing ``wrench`` as well as the constraints allow (eq. 2).

        Args:
            wrench: desired wrench W_b^d (6,) = [force [N], torque [N m]] about the reference
                point, world-aligned.
            p_feet: (4, 3) foot positions relative to that point, world-aligned [m].
            stance: (4,) bool, feet that may push (FL, FR, RL, RR).
            closed_form: try the unconstrained optimum first (with ``unconstrained_first``);
                False when the caller has already found it infeasible.

        Returns:
            (4, 3) ground reaction forces on the feet, world-aligned [N]; zero for swing feet.
            The array is owned by the solver and overwritten by the next call.
        """
        key = stance.tobytes()  # a cheap, exact key of the stance set (4 bytes)
        if key == _NO_STANCE:
            self._F[:] = 0.0
            return self._F
        if (
            closed_form
            and self.params.unconstrained_first
            and self._unconstrained(wrench, p_feet, stance)
        ):
            self.closed_form += 1
            return self._F
        self._fill_cost(wrench, p_feet)
        qp = self._qp
        if key == self._bounds_key:
            qp.update(H=self._H, g=self._g)  # type: ignore[attr-defined]
        else:  # passing the box costs ~30 us even unchanged (measured): only on a switch
            self._set_bounds(stance)
            qp.update(H=self._H, g=self._g, l_box=self._lo, u_box=self._hi)  # type: ignore[attr-defined]
        qp.solve()  # type: ignore[attr-defined]
        status = self.last_status = self._info.status
        x: FloatArray | None = self._x
        if status != _SOLVED or not math.isfinite(self._x.sum()):  # as _result(), inlined
            x = None
        if x is None and math.isfinite(float(self._g.sum())):
            x = self._cold_retry(wrench, p_feet, stance)
        if x is None:
            return self._fail(wrench, stance)
        np.copyto(self._F_flat, x)
        if key != _ALL_STANCE:
            self._F *= stance[:, None]  # exact zeros for the swing feet (their box is [0, 0])
        return self._F

    def _unconstrained(self, wrench: FloatArray, p_feet: FloatArray, stance: BoolArray) -> bool:
        """Write the unconstrained optimum over the stance feet into ``_F`` and return True
        when it meets every constraint (then it is the QP's solution); else False, ``_F``
        unspecified. Non-finite inputs give False (every comparison with NaN fails)."""
        p = self.params
        return bool(
            _unconstrained_kernel(
                wrench, p_feet, stance, self._reg, p.mu, p.f_min, p.f_max, self._F
            )
        )

    def _fill_cost(self, wrench: FloatArray, p_feet: FloatArray) -> None:
        """H = Aᵀ Q A + R,  g = -Aᵀ Q W (only the wrench rows of A meet W)."""
        np.matmul(_SKEW_ROWS, p_feet.reshape(_N), out=self._torque_rows)  # = wrench_map
        np.multiply(self._A, self._q, out=self._QA)
        np.matmul(self._A_T, self._QA, out=self._H)
        np.multiply(wrench, self._neg_q6, out=self._qw)
        np.matmul(self._A6_T, self._qw, out=self._g)

    def _result(self) -> FloatArray | None:
        """The last solution, or None when it did not converge or is not finite."""
        self.last_status = self._info.status
        x: FloatArray = self._x
        if self.last_status != _SOLVED or not math.isfinite(x.sum()):
            return None
        return x

    def _cold_retry(
        self, wrench: FloatArray, p_feet: FloatArray, stance: BoolArray
    ) -> FloatArray | None:
        """Solve the same problem again from a fresh solver without warm start.

        Warm-started from the previous tick's duals, proxsuite occasionally declares a feasible
        problem primal infeasible. Measured: ``servo_disturbance`` with the paper's IBVS law had
        one such tick in 25 s, a ``sag_bottle`` variant of ``sag bench`` had two; with this
        retry both ran with no fallback (one cold retry each).
        """
        self.cold_retries += 1
        qp = self._make_solver()
        self._use_solver(qp)
        self._fill_cost(wrench, p_feet)
        self._set_bounds(stance)
        qp.settings.initial_guess = _PROXQP.InitialGuess.NO_INITIAL_GUESS  # type: ignore[attr-defined]
        qp.update(H=self._H, g=self._g, l_box=self._lo, u_box=self._hi)  # type: ignore[attr-defined]
        qp.solve()  # type: ignore[attr-defined]
        qp.settings.initial_guess = _PROXQP.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT  # type: ignore[attr-defined]
        return self._result()

    def _fail(self, wrench: FloatArray, stance: BoolArray) -> FloatArray:
        """Fallback: the desired vertical force split evenly among the stance feet."""
        self.failures += 1
        if self.failures == 1 or self.failures % 1000 == 0:  # no log storm at 1 kHz
            _log.warning("force QP failed (%s, %d so far); even split of f_z",
                         self.last_status, self.failures)  # fmt: skip
        self._use_solver(self._make_solver())  # drop the warm start that led here
        p = self.params
        fz_total = wrench[2] if np.isfinite(wrench[2]) else 0.0
        fz = float(np.clip(fz_total / np.count_nonzero(stance), p.f_min, p.f_max))
        self._F[:] = 0.0
        self._F[stance, 2] = fz
        return self._F


@kernel
def _unconstrained_kernel(
    wrench: FloatArray, p_feet: FloatArray, stance: BoolArray, reg: FloatArray, mu: float,
    f_min: float, f_max: float, forces: FloatArray,
) -> bool:  # fmt: skip
    """:meth:`ForceQP._unconstrained`, compiled (numba): the stance feet's unconstrained optimum
    into ``forces`` (4, 3) and whether it meets every constraint. Scalar IEEE double arithmetic
    in the order written (bit-identical to the same sums on Python floats)."""
    # K = A_s A_sᵀ + r Q⁻¹ = [[k I + Λ_f, [c]xᵀ], [[c]x, D + Λ_t]] with c = Σ p_i and
    # D = Σ |p_i|² I − p_i p_iᵀ
    cx = cy = cz = dxx = dyy = dzz = dxy = dxz = dyz = 0.0
    k = 0.0
    for i in range(4):
        if not stance[i]:
            continue
        px, py, pz = p_feet[i, 0], p_feet[i, 1], p_feet[i, 2]
        k += 1.0
        cx, cy, cz = cx + px, cy + py, cz + pz
        xx, yy, zz = px * px, py * py, pz * pz
        dxx, dyy, dzz = dxx + yy + zz, dyy + xx + zz, dzz + xx + yy
        dxy, dxz, dyz = dxy - px * py, dxz - px * pz, dyz - py * pz
    rfx, rfy, rfz, rtx, rty, rtz = reg[0], reg[1], reg[2], reg[3], reg[4], reg[5]
    ax, ay, az = 1.0 / (k + rfx), 1.0 / (k + rfy), 1.0 / (k + rfz)  # the force block⁻¹
    wfx, wfy, wfz, wtx, wty, wtz = wrench[0], wrench[1], wrench[2], wrench[3], wrench[4], wrench[5]
    # y_t from the Schur complement S = D + Λ_t − [c]x diag(a) [c]xᵀ,
    # S y_t = W_t − c × (a ⊙ W_f); then y_f = a ⊙ (W_f + c × y_t)
    ux, uy, uz = ax * wfx, ay * wfy, az * wfz
    ytx, yty, ytz = solve3_sym(
        dxx + rtx - (ay * cz * cz + az * cy * cy),
        dxy + az * cx * cy,
        dxz + ay * cx * cz,
        dyy + rty - (ax * cz * cz + az * cx * cx),
        dyz + ax * cy * cz,
        dzz + rtz - (ax * cy * cy + ay * cx * cx),
        wtx - (cy * uz - cz * uy),
        wty - (cz * ux - cx * uz),
        wtz - (cx * uy - cy * ux),
    )  # fmt: skip
    yfx = ax * (wfx + cy * ytz - cz * yty)
    yfy = ay * (wfy + cz * ytx - cx * ytz)
    yfz = az * (wfz + cx * yty - cy * ytx)
    # F_i = y_f + y_t × p_i for a stance foot, zero for a swing foot
    for i in range(4):
        if not stance[i]:
            forces[i, 0] = forces[i, 1] = forces[i, 2] = 0.0
            continue
        px, py, pz = p_feet[i, 0], p_feet[i, 1], p_feet[i, 2]
        fx = yfx + yty * pz - ytz * py
        fy = yfy + ytz * px - ytx * pz
        fz = yfz + ytx * py - yty * px
        # the constraints the solver gets (friction_pyramid, _set_bounds); the box
        # |f_x|, |f_y| <= mu f_max follows from the pyramid and f_z <= f_max
        if not (f_min <= fz <= f_max and abs(fx) <= mu * fz and abs(fy) <= mu * fz):
            return False
        forces[i, 0], forces[i, 1], forces[i, 2] = fx, fy, fz
    return True
