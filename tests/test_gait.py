"""Gait schedule: phases, duty factor, diagonal pairing, smooth start and stop."""

from __future__ import annotations

import numpy as np
import pytest

from sag_app.control.gait import GaitSchedule
from sag_app.control.locomotion_params import GaitParams
from sag_app.control.references import GaitMode
from sag_app.errors import ConfigError

DT = 0.001


def _run(gait: GaitSchedule, seconds: float, mode: GaitMode) -> np.ndarray:
    """Stance flags of every tick, (n, 4)."""
    out = []
    for _ in range(round(seconds / DT)):
        gait.update(DT, mode)
        out.append(gait.stance.copy())
    return np.array(out)


def test_stand_keeps_all_feet_down() -> None:
    gait = GaitSchedule(GaitParams())
    st = _run(gait, 2.0, GaitMode.STAND)
    assert st.all()
    assert gait.mode is GaitMode.STAND


def test_trot_duty_and_frequency() -> None:
    p = GaitParams(step_freq=1.3, duty=0.6)
    gait = GaitSchedule(p)
    st = _run(gait, 10.0, GaitMode.TROT)
    # duty: the fraction of time each leg is in stance
    np.testing.assert_allclose(st.mean(axis=0), 0.6, atol=0.01)
    # frequency: number of lift-offs per leg per second
    lift = (st[:-1] & ~st[1:]).sum(axis=0)
    np.testing.assert_allclose(lift / 10.0, 1.3, atol=0.11)
    assert gait.swing_duration == pytest.approx(0.4 / 1.3)


def test_diagonal_pairs_move_together_and_alternate() -> None:
    gait = GaitSchedule(GaitParams())
    st = _run(gait, 5.0, GaitMode.TROT)
    fl, fr, rl, rr = st.T
    assert np.array_equal(fl, rr) and np.array_equal(fr, rl)
    assert not np.any(~fl & ~fr)  # the two pairs never swing together
    # duty 0.6: four-feet double support 2 x 0.1 of each cycle
    np.testing.assert_allclose(st.all(axis=1).mean(), 0.2, atol=0.01)


def test_swing_phase_runs_zero_to_one() -> None:
    gait = GaitSchedule(GaitParams())
    phases = []
    for _ in range(2000):
        gait.update(DT, GaitMode.TROT)
        phases.append(gait.swing_phase[0])
    phases_arr = np.array(phases)
    swinging = phases_arr[phases_arr > 0]
    assert swinging.max() > 0.99 and swinging.min() < 0.01
    assert np.all(np.diff(phases_arr)[np.diff(phases_arr) > -0.5] >= 0)


def test_start_begins_in_double_support() -> None:
    gait = GaitSchedule(GaitParams())
    _run(gait, 0.5, GaitMode.STAND)
    st = _run(gait, 0.05, GaitMode.TROT)
    assert st.all()  # the first 0.1 cycle = 77 ms keeps all feet down
    assert gait.mode is GaitMode.TROT


def test_stop_waits_for_touchdown() -> None:
    gait = GaitSchedule(GaitParams())
    _run(gait, 0.2, GaitMode.TROT)  # phase 0.26: FR and RL in swing
    assert not gait.stance[1]
    mid_swing = gait.swing_phase[1]
    assert 0.0 < mid_swing < 1.0
    gait.update(DT, GaitMode.STAND)
    assert gait.mode is GaitMode.TROT and not gait.stance[1]  # not dropped mid-air
    st = _run(gait, 0.5, GaitMode.STAND)
    assert gait.mode is GaitMode.STAND and st[-1].all()
    n_down = np.argmax(st.all(axis=1))
    # stopped at the scheduled touchdown, within a tick
    assert n_down * DT == pytest.approx((0.5 - 0.26) / 1.3, abs=0.01)
    assert st[n_down:].all()


def test_stop_in_double_support_is_immediate() -> None:
    gait = GaitSchedule(GaitParams())
    _run(gait, 0.01, GaitMode.TROT)
    gait.update(DT, GaitMode.STAND)
    assert gait.mode is GaitMode.STAND


def test_lift_off_and_touch_down_events() -> None:
    gait = GaitSchedule(GaitParams())
    lifts = np.zeros(4, dtype=int)
    downs = np.zeros(4, dtype=int)
    for _ in range(round(1.05 / 1.3 / DT)):
        gait.update(DT, GaitMode.TROT)
        lifts += gait.lift_off
        downs += gait.touch_down
    np.testing.assert_array_equal(lifts, 1)
    np.testing.assert_array_equal(downs, 1)


def test_early_touchdown() -> None:
    gait = GaitSchedule(GaitParams(early_touchdown_phase=0.6))
    out = np.zeros(4, dtype=bool)
    contact = np.ones(4, dtype=bool)
    while not (gait.swing_phase[1] > 0.3):
        gait.update(DT, GaitMode.TROT)
    assert not gait.stance_with_contact(contact, out)[1]  # too early: ignore the contact
    while not (gait.swing_phase[1] > 0.7):
        gait.update(DT, GaitMode.TROT)
    assert gait.stance_with_contact(contact, out)[1]
    assert not gait.stance_with_contact(~contact, out)[1]


def test_trot_needs_duty_at_least_half() -> None:
    with pytest.raises(ConfigError):
        GaitParams(duty=0.4)
