"""The wrist's rate bound in feature space (``arm.ibvs.rate_bound = "features"``).

The kernel solves a box-constrained least squares exactly; its answer is checked by the
optimality conditions of that convex problem (the gradient of the cost is zero on the free
joints and points out of the box on the bound ones), which no other bounded rate satisfies.
"""

from __future__ import annotations

import numpy as np
import pytest

from sag_app.control.arm_params import IbvsParams, RateBound
from sag_app.control.wrist_reference import bounded_rate_kernel
from sag_app.profiles import Profile, profile_table

RATE = 1.2218


def _solve(
    A: np.ndarray, qdot: np.ndarray, w: np.ndarray, q: np.ndarray | None = None, mu: float = 0.0
) -> np.ndarray:
    q = np.zeros(3) if q is None else q
    out = np.zeros(3)
    bounded_rate_kernel(A, qdot, q, -np.ones(3), np.ones(3), RATE, w, mu, np.zeros((9, 3)),
                        np.zeros(3, np.intp), out)  # fmt: skip
    return out


def _cost(A: np.ndarray, w: np.ndarray, qdot: np.ndarray, x: np.ndarray, mu: float) -> float:
    r = w * (A @ (x - qdot))
    p = x - np.clip(qdot, -RATE, RATE)
    return float(r @ r + mu**2 * (p @ p))


@pytest.mark.parametrize("case", range(200))
def test_the_bounded_rate_is_the_optimum_of_its_least_squares(case: int) -> None:
    rng = np.random.default_rng(case)
    A = rng.standard_normal((3, 3))
    qdot = rng.standard_normal(3) * 3.0
    w = rng.uniform(0.05, 1.0, 3)
    mu = 0.0 if case % 2 else 0.3
    x = _solve(A, qdot, w, mu=mu)
    assert np.all(np.abs(x) <= RATE + 1e-12)
    clipped = np.clip(qdot, -RATE, RATE)
    g = A.T @ (w**2 * (A @ (x - qdot))) + mu**2 * (x - clipped)  # the cost's gradient (halved)
    scale = np.abs(A).max() ** 2 * np.abs(qdot).max()
    for k in range(3):
        if abs(x[k]) < RATE - 1e-9:
            assert abs(g[k]) < 1e-9 * scale  # free: stationary
        else:
            assert g[k] * np.sign(x[k]) <= 1e-9 * scale  # bound: the cost falls outwards
    # the per-joint clip is feasible, so never better
    assert _cost(A, w, qdot, x, mu) <= _cost(A, w, qdot, clipped, mu) + 1e-12


def test_a_command_within_the_bound_is_returned_as_it_is() -> None:
    rng = np.random.default_rng(1)
    qdot = np.array([0.3, -1.2, 1.0])
    x = _solve(rng.standard_normal((3, 3)), qdot, np.ones(3), mu=0.3)
    assert x.tobytes() == qdot.tobytes()


def test_a_joint_at_its_limit_is_not_driven_past_it() -> None:
    A = np.eye(3) + 0.3
    x = _solve(A, np.array([3.0, 0.2, -0.1]), np.ones(3), q=np.array([1.0, 0.0, 0.0]))
    assert x[0] == 0.0  # at its upper limit, asked to go further


def test_the_heavier_row_keeps_its_motion() -> None:
    """Features 0 and 1 are the sum and the difference of joints 0 and 1; the command (2, 0)
    asks both to move by 2, and the bound cuts joint 0 to 1.22: the row weighted more gets
    nearer its commanded motion than the per-joint clip's 1.22."""
    A = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
    qdot = np.array([2.0, 0.0, 0.0])
    first = A @ _solve(A, qdot, np.array([1.0, 0.1, 0.1]))
    second = A @ _solve(A, qdot, np.array([0.1, 1.0, 0.1]))
    assert first[0] > 1.9 and second[1] > 1.9
    assert first[1] < RATE and second[0] < RATE


def test_the_damping_holds_a_singular_wrist_near_the_clip() -> None:
    """Rows 0 and 2 nearly equal (the wrist near J6 = 0): undamped, the answer runs along the
    near-null direction; damped, it stays near the joint-by-joint clip."""
    A = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 1.0 + 1e-3]])
    qdot = np.array([3.0, 0.5, -2.0])
    clipped = np.clip(qdot, -RATE, RATE)
    free = _solve(A, qdot, np.array([1.0, 1.0, 0.1]))
    damped = _solve(A, qdot, np.array([1.0, 1.0, 0.1]), mu=0.3)
    assert np.linalg.norm(damped - clipped) < np.linalg.norm(free - clipped)


def test_features_is_the_default_and_the_paper_profile_clips() -> None:
    assert IbvsParams().rate_bound is RateBound.FEATURES
    assert profile_table(Profile.PAPER)["arm"]["ibvs"]["rate_bound"] == "clip"
