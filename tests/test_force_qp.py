"""Ground-force QP (eq. 2): constraints, wrench reproduction, swing feet, failure path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sag_app.control.force_qp import ForceQP, friction_pyramid, wrench_map
from sag_app.control.locomotion_params import ForceQPParams
from sag_app.errors import ConfigError

# feet at home relative to the base origin, standing height 0.5 m
P_HOME = np.array(
    [[0.41, 0.264, -0.47], [0.41, -0.264, -0.47], [-0.41, 0.264, -0.47], [-0.41, -0.264, -0.47]]
)
WEIGHT = 140.0 * 9.81
ALL = np.ones(4, dtype=bool)
TROT_A = np.array([True, False, False, True])  # FL + RR in stance


def _check_constraints(f: np.ndarray, stance: np.ndarray, p: ForceQPParams) -> None:
    tol = 1e-3
    assert np.all(f[~stance] == 0.0)
    fz = f[stance, 2]
    assert np.all(fz >= p.f_min - tol) and np.all(fz <= p.f_max + tol)
    assert np.all(np.abs(f[stance, 0]) <= p.mu * fz + tol)
    assert np.all(np.abs(f[stance, 1]) <= p.mu * fz + tol)


def test_wrench_map_matches_cross_product() -> None:
    rng = np.random.default_rng(0)
    p = rng.normal(size=(4, 3))
    f = rng.normal(size=(4, 3))
    w = wrench_map(p) @ f.ravel()
    np.testing.assert_allclose(w[:3], f.sum(axis=0))
    np.testing.assert_allclose(w[3:], np.cross(p, f).sum(axis=0))


def test_pyramid_rows() -> None:
    c = friction_pyramid(0.5)
    inside = np.tile([0.4, -0.4, 1.0], 4)
    outside = np.tile([0.6, 0.0, 1.0], 4)
    assert np.all(c @ inside <= 0.0)
    assert np.any(c @ outside > 0.0)


def test_standing_reproduces_gravity_wrench() -> None:
    qp = ForceQP(ForceQPParams())
    w = np.array([0.0, 0.0, WEIGHT, 0.0, 0.0, 0.0])
    f = qp.solve(w, P_HOME, ALL)
    np.testing.assert_allclose(wrench_map(P_HOME) @ f.ravel(), w, atol=0.5)
    np.testing.assert_allclose(f[:, 2], WEIGHT / 4, rtol=1e-2)
    _check_constraints(f, ALL, qp.params)
    assert qp.failures == 0


def test_trot_pair_zero_swing_forces_and_wrench() -> None:
    qp = ForceQP(ForceQPParams())
    # a wrench made by feasible forces of the diagonal pair is reproduced
    f_true = np.array([[30.0, -20.0, 700.0], [0, 0, 0], [0, 0, 0], [-10.0, 25.0, 650.0]])
    w = wrench_map(P_HOME) @ f_true.ravel()
    f = qp.solve(w, P_HOME, TROT_A)
    _check_constraints(f, TROT_A, qp.params)
    np.testing.assert_allclose(wrench_map(P_HOME) @ f.ravel(), w, atol=1.0)


def test_friction_limits_infeasible_tangential_wrench() -> None:
    p = ForceQPParams(mu=0.3)
    qp = ForceQP(p)
    w = np.array([0.8 * WEIGHT, 0.0, WEIGHT, 0.0, 0.0, 0.0])  # needs mu >= 0.8
    f = qp.solve(w, P_HOME, ALL)
    _check_constraints(f, ALL, p)
    assert f[:, 0].sum() <= 0.3 * f[:, 2].sum() + 1e-2
    assert f[:, 0].sum() > 0.25 * WEIGHT  # pushes as much as friction allows


def test_unilateral_when_pulling() -> None:
    p = ForceQPParams()
    qp = ForceQP(p)
    f = qp.solve(np.array([0.0, 0.0, -500.0, 0.0, 0.0, 0.0]), P_HOME, ALL)
    _check_constraints(f, ALL, p)
    np.testing.assert_allclose(f[:, 2], p.f_min, atol=1e-2)


def test_no_stance_gives_zero() -> None:
    qp = ForceQP(ForceQPParams())
    f = qp.solve(np.array([0, 0, WEIGHT, 0, 0, 0.0]), P_HOME, np.zeros(4, dtype=bool))
    assert np.all(f == 0.0)


def test_failure_is_counted_and_falls_back() -> None:
    # the solver path (the closed form would answer this feasible problem exactly)
    qp = ForceQP(ForceQPParams(max_iter=1, eps_abs=1e-10, unconstrained_first=False))
    w = np.array([100.0, 50.0, WEIGHT, 20.0, -30.0, 5.0])
    f = qp.solve(w, P_HOME, TROT_A)
    assert qp.cold_retries == 1 and qp.failures == 1  # retried cold first, failed again
    np.testing.assert_allclose(f[TROT_A, 2], WEIGHT / 2)
    assert np.all(f[~TROT_A] == 0.0) and np.all(f[:, :2] == 0.0)


def test_nan_wrench_falls_back_to_bounded_split() -> None:
    qp = ForceQP(ForceQPParams(max_iter=1))  # the NaN cost fails however long it iterates
    f = qp.solve(np.full(6, np.nan), P_HOME, ALL)
    assert qp.failures == 1 and qp.cold_retries == 0  # nothing to retry with a NaN cost
    assert np.all(np.isfinite(f))


def test_params_cross_check() -> None:
    with pytest.raises(ConfigError):
        ForceQPParams(f_min=100.0, f_max=50.0)


def _stances() -> st.SearchStrategy[np.ndarray]:
    """Every non-empty stance set (FL, FR, RL, RR)."""
    bits = st.integers(min_value=1, max_value=15)
    return bits.map(lambda b: np.array([(b >> i) & 1 == 1 for i in range(4)]))


def _wrenches(
    force: float, fz: tuple[float, float], torque: float
) -> st.SearchStrategy[np.ndarray]:
    """Wrenches with |f_x|, |f_y| <= force, f_z in fz, every |torque| <= torque."""
    f, t = st.floats(-force, force), st.floats(-torque, torque)
    return st.tuples(f, f, st.floats(*fz), t, t, t).map(np.array)


@settings(max_examples=40, deadline=None)
@given(stance=_stances(), w=_wrenches(300.0, (200.0, 2500.0), 80.0))
def test_constraints_hold_for_random_wrenches(stance: np.ndarray, w: np.ndarray) -> None:
    p = dataclasses.replace(ForceQPParams(), mu=0.5)
    qp = ForceQP(p)
    f = qp.solve(w, P_HOME, stance)
    _check_constraints(f, stance, p)
    assert qp.failures == 0


def test_warm_start_sequence_stays_solved() -> None:
    qp = ForceQP(ForceQPParams())
    for k in range(200):
        stance = TROT_A if (k // 50) % 2 == 0 else ~TROT_A
        w = np.array([20 * np.sin(k / 10), 0.0, WEIGHT, 5.0, 10 * np.cos(k / 7), 0.0])
        f = qp.solve(w, P_HOME + 0.01 * np.sin(k / 5), stance)
        _check_constraints(f, stance, qp.params)
    assert qp.failures == 0


def test_the_solver_fills_the_wrench_map_of_its_feet() -> None:
    qp = ForceQP(ForceQPParams(unconstrained_first=False))
    p = np.random.default_rng(4).normal(size=(4, 3))
    qp.solve(np.array([0.0, 0.0, WEIGHT, 0.0, 0.0, 0.0]), p, ALL)
    np.testing.assert_array_equal(qp._A[:6], wrench_map(p))


def _solver_only(p: ForceQPParams) -> ForceQP:
    return ForceQP(dataclasses.replace(p, unconstrained_first=False, eps_abs=1e-9))


@settings(max_examples=60, deadline=None)
@given(stance=_stances(), w=_wrenches(150.0, (600.0, 2000.0), 40.0), shift=st.floats(-0.08, 0.08))
def test_the_closed_form_is_the_solvers_optimum(
    stance: np.ndarray, w: np.ndarray, shift: float
) -> None:
    p_feet = P_HOME + shift * np.array([1.0, -0.5, 0.2])
    params = ForceQPParams()
    qp = ForceQP(params)
    f = qp.solve(w, p_feet, stance).copy()
    reference = _solver_only(params).solve(w, p_feet, stance)
    _check_constraints(f, stance, params)
    if qp.closed_form:  # the unique optimum: the tightly solved QP's, to its tolerance
        np.testing.assert_allclose(f, reference, atol=1e-4)
        # the KKT point with zero multipliers: the cost's gradient vanishes on the stance feet
        qp._fill_cost(w, p_feet)
        grad = (qp._H @ f.ravel() + qp._g).reshape(4, 3)
        np.testing.assert_allclose(grad[stance], 0.0, atol=1e-7)


def test_the_closed_form_answers_the_feasible_gaits_and_not_an_active_constraint() -> None:
    qp = ForceQP(ForceQPParams())
    stand = np.array([0.0, 0.0, WEIGHT, 0.0, 0.0, 0.0])
    for stance in (ALL, TROT_A, ~TROT_A):
        qp.solve(stand, P_HOME, stance)
    assert qp.closed_form == 3  # standing and both trot pairs
    # three legs, the weight over the diagonal of two: the third foot's f_z >= f_min is active
    f = qp.solve(stand, P_HOME, np.array([True, True, True, False]))
    assert qp.closed_form == 3
    np.testing.assert_allclose(f[0, 2], qp.params.f_min, atol=1e-2)
    # pulling up: unconstrained, the feet would pull; f_z >= f_min is active
    f = qp.solve(np.array([0.0, 0.0, -500.0, 0.0, 0.0, 0.0]), P_HOME, ALL)
    assert qp.closed_form == 3
    np.testing.assert_allclose(f[:, 2], qp.params.f_min, atol=1e-2)
    # friction: a tangential force beyond mu f_z goes to the solver too
    qp.solve(np.array([0.8 * WEIGHT, 0.0, WEIGHT, 0.0, 0.0, 0.0]), P_HOME, ALL)
    assert qp.closed_form == 3 and qp.failures == 0
