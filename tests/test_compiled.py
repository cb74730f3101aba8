"""The hot path's compiled kernels give the bits their own source gives when interpreted.

Each kernel (``sag_app.control.compiled.kernel``) is called compiled and, through numba's
``py_func``, as the plain Python function it was compiled from, on the same random inputs; the
outputs must be bitwise equal. This is what lets the kernels replace Python-float code without
moving a trajectory: it fails if the compiled code fuses multiply-adds, reorders a sum, uses
another libm or drops a branch.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from sag_app.control.fastmath import _clip_kernel, clip_into, solve3_sym, solve_gram3
from sag_app.control.force_qp import _unconstrained_kernel
from sag_app.control.horizontal_frame import _linear_rows_kernel
from sag_app.control.legs import _finish_kernel, _foot_forces_kernel
from sag_app.control.shelbow import _eq6_kernel
from sag_app.control.swing import _plan_kernel
from sag_app.control.trunk import _filter_kernel, _wrench_kernel, so3_log_floats
from sag_app.control.visual_servo import _least_squares3_kernel
from sag_app.control.wrist import _eq8_kernel
from sag_app.control.wrist_reference import _step_kernel, bounded_rate_kernel
from sag_app.robot.frames import rot_zy

N_CASES = 400


def _bits(x: Any) -> bytes:
    """Exact bytes of a float, a tuple of floats or an array (so -0.0 != 0.0, NaN == NaN)."""
    if isinstance(x, np.ndarray):
        return x.tobytes()
    if isinstance(x, tuple):
        return b"".join(_bits(v) for v in x)
    return np.float64(x).tobytes()


def _both(kernel: Any, make: Callable[[], tuple[Any, ...]], outputs: tuple[int, ...]) -> int:
    """Call ``kernel`` compiled and interpreted on N_CASES fresh argument tuples from ``make``;
    returns the number of cases compared. ``outputs``: indices of the arguments it writes."""
    for _ in range(N_CASES):
        args = make()
        mine = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
        ref = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
        got = kernel(*mine)
        want = kernel.py_func(*ref)
        assert _bits(got) == _bits(want), (args, got, want)
        for k in outputs:
            assert _bits(mine[k]) == _bits(ref[k]), (k, args, mine[k], ref[k])
    return N_CASES


rng = np.random.default_rng(20261220)


def _rotation() -> np.ndarray:
    yaw, pitch, roll = rng.uniform(-math.pi, math.pi, 3)
    c, s = math.cos(roll), math.sin(roll)
    return rot_zy(yaw, pitch) @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def test_solve3_sym_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        a = rng.standard_normal((3, 3))
        m = a @ a.T + 0.1 * np.eye(3)
        return (m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2], *rng.standard_normal(3))

    assert _both(solve3_sym, lambda: tuple(float(x) for x in make()), ()) == N_CASES


@pytest.mark.parametrize("near_pi", [False, True])
def test_so3_log_compiled_equals_interpreted(near_pi: bool) -> None:
    def make() -> tuple[float, ...]:
        if near_pi:  # the symmetric-part branch: angles within 1e-3 of pi
            axis = rng.standard_normal(3)
            axis /= np.linalg.norm(axis)
            angle = math.pi - rng.uniform(0.0, 9e-4)
            k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            rot = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
        else:
            rot = _rotation()
        return tuple(float(x) for x in rot.ravel())

    assert _both(so3_log_floats, make, ()) == N_CASES


@pytest.mark.parametrize("ff_mode", [0, 1, 2])
def test_trunk_wrench_compiled_equals_interpreted(ff_mode: int) -> None:
    def make() -> tuple[Any, ...]:
        yaw = float(rng.uniform(-4, 4))
        return (
            np.asfortranarray(_rotation()),  # the Horizontal Frame's R_wb is a Fortran view
            rng.standard_normal(27),
            rng.standard_normal(3),
            rng.standard_normal(12),
            float(rng.uniform(-4, 4)),
            float(rng.uniform(-0.3, 0.3)),
            math.cos(yaw),
            math.sin(yaw),
            rng.uniform(1.0, 5000.0, (4, 3)),
            rng.standard_normal(6) * 100.0,
            rng.standard_normal(27) * 100.0,
            ff_mode,
            float(rng.uniform(500.0, 2000.0)),
            np.zeros(12),
            np.zeros(6),
        )

    assert _both(_wrench_kernel, make, (13, 14)) == N_CASES


def test_trunk_acceleration_filter_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        alpha = float(rng.uniform(0.01, 1.0))
        return (
            rng.standard_normal(21),
            rng.standard_normal(21),
            alpha / 1e-3,
            1.0 - alpha,
            rng.standard_normal(21) * 10.0,
            (rng.uniform(size=21) < 0.5).astype(np.float64),
            np.zeros(21),
        )

    assert _both(_filter_kernel, make, (1, 4, 6)) == N_CASES


def test_force_qp_closed_form_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        feet = np.array([[0.4, 0.3], [0.4, -0.3], [-0.4, 0.3], [-0.4, -0.3]])
        stance = rng.uniform(size=4) < 0.8
        wrench = np.array([0.0, 0.0, 1400.0, 0.0, 0.0, 0.0]) + rng.standard_normal(6) * 60.0
        return (
            wrench,
            np.column_stack([feet, np.full(4, -0.5)]) + 0.05 * rng.standard_normal((4, 3)),
            stance,
            rng.uniform(1e-6, 1e-3, 6),
            0.6,
            20.0,
            float(rng.uniform(300.0, 1500.0)),  # a low f_max: some cases are infeasible
            np.zeros((4, 3)),
        )

    assert _both(_unconstrained_kernel, make, (7,)) == N_CASES


@pytest.mark.parametrize("moving", [False, True])
def test_shelbow_eq6_compiled_equals_interpreted(moving: bool) -> None:
    def make() -> tuple[Any, ...]:
        jac = rng.standard_normal((3, 27))
        h = rng.standard_normal(27)
        posture = rng.standard_normal(4)
        q = posture.copy() if rng.uniform() < 0.1 else rng.standard_normal(4)  # no posture torque
        v = np.zeros(4) if (q == posture).all() else rng.standard_normal(4)
        return (
            rng.uniform(100.0, 1000.0, 3),
            rng.uniform(10.0, 100.0, 3),
            *(rng.standard_normal(3) for _ in range(4)),
            jac[:, 20:24],  # the Shelbow columns: a strided view
            h[20:24],
            q,
            v,
            posture,
            rng.standard_normal(4) if moving else np.zeros(4),
            float(rng.uniform(1.0, 50.0)),
            float(rng.uniform(0.1, 5.0)),
            moving,
            np.zeros(3),
            np.zeros(4),
        )

    assert _both(_eq6_kernel, make, (15, 16)) == N_CASES


def test_swing_plan_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        return (
            rng.uniform(0.0, 1.0, 4),
            rng.uniform(size=4) < 0.5,
            rng.standard_normal((4, 3)),
            rng.standard_normal((4, 3)),
            rng.standard_normal((4, 2)),
            *(float(x) for x in rng.standard_normal(6)),
            float(rng.uniform(0.2, 0.5)),  # t_swing
            float(rng.uniform(0.3, 0.9)),  # replan_until
            0.1,
            0.02,
            np.zeros((4, 2, 3)),
        )

    assert _both(_plan_kernel, make, (3, 15)) == N_CASES


def test_leg_law_kernels_compiled_equal_interpreted() -> None:
    def forces() -> tuple[Any, ...]:
        return (
            rng.standard_normal((4, 3)) * 300.0,
            rng.uniform(size=4) < 0.6,
            rng.standard_normal((4, 3)) * 0.05,
            rng.standard_normal((4, 3)),
            rng.uniform(100.0, 3000.0, 3),
            rng.uniform(1.0, 100.0, 3),
            np.zeros((4, 3)),
        )

    def finish() -> tuple[Any, ...]:
        return (
            rng.standard_normal((4, 3)) * 150.0,  # some beyond the limits
            rng.uniform(size=4) < 0.6,
            rng.standard_normal((4, 3)) * 20.0,
            rng.standard_normal((4, 3)),
            bool(rng.uniform() < 0.8),
            float(rng.choice([0.0, 2.0])),
            np.array([150.0, 208.0, 249.0]),
            np.zeros((4, 3)),
        )

    assert _both(_foot_forces_kernel, forces, (6,)) == N_CASES
    assert _both(_finish_kernel, finish, (0, 7)) == N_CASES


def test_wrist_reference_step_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        n = int(rng.choice([3, 7]))
        lo = rng.uniform(-3.0, -1.0, n)
        lo[rng.uniform(size=n) < 0.3] = -np.inf  # continuous joints
        return (
            rng.standard_normal(n) * 2.0,  # some beyond the rate bound
            1e-3 if rng.uniform() < 0.7 else 1.0 / 30.0,
            lo,
            -lo,
            1.2218,
            rng.uniform(-3.2, 3.2, n),  # some outside the limits
            np.zeros(n),
        )

    assert _both(_step_kernel, make, (5, 6)) == N_CASES
    bad = np.array([0.1, np.nan, 0.2])
    q = np.zeros(3)
    assert not _step_kernel(bad, 1e-3, -np.ones(3), np.ones(3), 1.0, q, np.zeros(3))
    assert not q.any()  # nothing written


def test_bounded_rate_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        q = rng.uniform(-1.0, 1.0, 3)
        q[rng.integers(3)] = float(rng.choice([-1.0, 1.0]))  # one joint at a limit, often
        return (
            rng.standard_normal((3, 3)),
            rng.standard_normal(3) * 3.0,
            q,
            -np.ones(3),
            np.ones(3),
            float(rng.uniform(0.5, 2.0)),
            rng.uniform(0.05, 1.0, 3),
            float(rng.uniform(0.0, 0.5)),
            np.zeros((9, 3)),
            np.zeros(3, np.intp),
            np.zeros(3),
        )

    assert _both(bounded_rate_kernel, make, (10,)) == N_CASES


def test_wrist_eq8_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        return (
            *(rng.standard_normal(3) for _ in range(4)),
            rng.standard_normal(27)[24:27],
            float(rng.uniform(1.0, 100.0)),
            float(rng.uniform(0.1, 10.0)),
            np.zeros(3),
        )

    assert _both(_eq8_kernel, make, (7,)) == N_CASES


def test_horizontal_frame_rows_compiled_equal_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        return (
            rng.standard_normal((6, 27)),
            _rotation(),
            rng.standard_normal(3),
            rng.standard_normal(3),
            rng.standard_normal(27),
            np.zeros((6, 27)),
        )

    assert _both(_linear_rows_kernel, make, (5,)) == N_CASES


def test_clip_compiled_equals_interpreted_and_keeps_nan() -> None:
    def make() -> tuple[Any, ...]:
        x = rng.standard_normal(7) * 100.0
        x[rng.uniform(size=7) < 0.1] = np.nan
        return (x, np.full(7, -40.0), np.full(7, 40.0))

    assert _both(_clip_kernel, make, (0,)) == N_CASES
    x = np.array([np.nan, 50.0, -50.0, 1.0])
    np.testing.assert_array_equal(
        clip_into(x, np.full(4, -40.0), np.full(4, 40.0)),
        np.clip(np.array([np.nan, 50.0, -50.0, 1.0]), -40.0, 40.0),
    )


def test_compensation_least_squares_compiled_equals_interpreted() -> None:
    def make() -> tuple[Any, ...]:
        return (rng.standard_normal((3, 3)), rng.standard_normal(3), 1e-8, np.zeros(3))

    assert _both(_least_squares3_kernel, make, (3,)) == N_CASES


@pytest.mark.parametrize("n", [3, 4, 7])
def test_gram_solve_compiled_equals_interpreted_and_solves(n: int) -> None:
    def make() -> tuple[Any, ...]:
        return (rng.standard_normal((3, 27))[:, 20 : 20 + n], *rng.standard_normal(3), 1e-8)

    assert _both(solve_gram3, make, ()) == N_CASES
    A, r = rng.standard_normal((3, n)), rng.standard_normal(3)
    expected = np.linalg.solve(A @ A.T + 1e-8 * np.eye(3), r)
    np.testing.assert_allclose(solve_gram3(A, *r, 1e-8), expected, rtol=1e-9, atol=1e-12)
