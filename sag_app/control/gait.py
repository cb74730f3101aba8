"""Gait schedule: standing and the walking trot with diagonal pairs (FL+RR, FR+RL).

One cycle clock ``phase`` in [0, 1) advances at the step frequency. Leg ``i`` has the phase
``phi_i = (phase + offset_i) mod 1`` with offset 0 for FL and RR and 0.5 for FR and RL; it is in
stance while ``phi_i < duty`` and in swing after, so with duty > 0.5 the cycle has two
four-feet double-support windows, ``[0, duty - 0.5)`` and ``[0.5, duty)``.

Start and stop are smooth: a trot starts from standing at ``phase = 0``, i.e. at the beginning
of a double-support window, and a stop request lets the legs in swing finish and switches to
standing when the clock enters the next double-support window (all four feet down).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sag_app.control.locomotion_params import GaitParams
from sag_app.control.references import GaitMode

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: phase offsets of FL, FR, RL, RR: diagonal pairs share a phase
TROT_OFFSETS = np.array([0.0, 0.5, 0.5, 0.0])
_O0, _O1, _O2, _O3 = TROT_OFFSETS.tolist()


def _leg_phases(phase: float) -> tuple[float, float, float, float]:
    """``phi_i = (phase + offset_i) mod 1`` of FL, FR, RL, RR, on Python floats."""
    return (phase + _O0) % 1.0, (phase + _O1) % 1.0, (phase + _O2) % 1.0, (phase + _O3) % 1.0


class GaitSchedule:
    """Stance/swing schedule of the four legs (FL, FR, RL, RR).

    Attributes:
        mode: the gait being executed (a stop request keeps TROT until the feet are down).
        phase: cycle phase in [0, 1).
        stance: (4,) scheduled stance flags.
        swing_phase: (4,) progress of the swing in [0, 1], 0 for stance legs.
        lift_off: (4,) legs that entered swing during the last :meth:`update`.
        touch_down: (4,) legs whose scheduled swing ended during the last :meth:`update`.
        any_lift_off: ``lift_off.any()`` (a Python bool).
        contact_stance: the last :meth:`stance_with_contact` result as a tuple of bools.
    """

    def __init__(self, params: GaitParams) -> None:
        """Start standing.

        Args:
            params: step frequency [Hz], duty factor, touchdown options.
        """
        self.params = params
        self.mode = GaitMode.STAND
        self.phase = 0.0
        self.stance = np.ones(4, dtype=bool)
        self.swing_phase = np.zeros(4)
        self.lift_off = np.zeros(4, dtype=bool)
        self.touch_down = np.zeros(4, dtype=bool)
        # the flags as Python tuples: the arrays above are written only when they change (a
        # list-to-array assignment costs a microsecond; the flags change a few times a second)
        self._stance_t: tuple[bool, ...] = (True,) * 4
        self._lift_t: tuple[bool, ...] = (False,) * 4
        self._down_t: tuple[bool, ...] = (False,) * 4
        self._swing_zero = True  # swing_phase is all 0.0
        self.any_lift_off = False  # lift_off.any(), as a Python bool
        self.contact_stance: tuple[bool, ...] = (True,) * 4  # the last stance_with_contact, bools
        self._swing_share = 1.0 - params.duty
        self._settled = False  # see _update_legs

    @property
    def period(self) -> float:
        """Cycle period [s]."""
        return 1.0 / self.params.step_freq

    @property
    def stance_duration(self) -> float:
        """Stance time of one leg [s]."""
        return self.params.duty * self.period

    @property
    def swing_duration(self) -> float:
        """Swing time of one leg [s]."""
        return (1.0 - self.params.duty) * self.period

    def update(self, dt: float, requested: GaitMode) -> None:
        """Advance the schedule by ``dt`` [s] towards the ``requested`` gait."""
        if self.mode is GaitMode.STAND and requested is not GaitMode.TROT and self._settled:
            return  # standing, and the last update stood too: every flag is already what it is
        if self.mode is GaitMode.STAND:
            if requested is GaitMode.TROT:
                self.mode = GaitMode.TROT
                self.phase = 0.0
        else:
            old = self.phase
            self.phase = (old + dt * self.params.step_freq) % 1.0
            if requested is GaitMode.STAND and self._entered_double_support(old, self.phase):
                self.mode = GaitMode.STAND
        self._update_legs()

    def _entered_double_support(self, old: float, new: float) -> bool:
        """Did the clock cross 0 or 0.5 (start of a double-support window)?"""
        crossed_half = old < 0.5 <= new
        wrapped = new < old
        return crossed_half or wrapped or self._all_down(new)

    def _all_down(self, phase: float) -> bool:
        f0, f1, f2, f3 = _leg_phases(phase)
        duty = self.params.duty
        return f0 < duty and f1 < duty and f2 < duty and f3 < duty

    def _update_legs(self) -> None:
        """Per-leg stance flags and swing phases of the four legs (FL, FR, RL, RR).

        On Python floats and tuples, written out for the four legs (the same maths as the array
        form; a comprehension's call costs more than its arithmetic here), and the flag arrays
        are written only when they change.
        """
        p0, p1, p2, p3 = prev = self._stance_t
        if self.mode is GaitMode.TROT:
            duty, share = self.params.duty, self._swing_share
            f0, f1, f2, f3 = _leg_phases(self.phase)
            s0, s1, s2, s3 = stance = (f0 < duty, f1 < duty, f2 < duty, f3 < duty)
            self.swing_phase[:] = (
                max((f0 - duty) / share, 0.0), max((f1 - duty) / share, 0.0),
                max((f2 - duty) / share, 0.0), max((f3 - duty) / share, 0.0),
            )  # fmt: skip
            self._swing_zero = False
        else:
            s0 = s1 = s2 = s3 = True
            stance = (True, True, True, True)
            if not self._swing_zero:
                self.swing_phase[:] = 0.0
                self._swing_zero = True
        if stance != prev:
            self.stance[:] = stance
            self._stance_t = stance
        lift_off = (p0 and not s0, p1 and not s1, p2 and not s2, p3 and not s3)
        if lift_off != self._lift_t:
            self.lift_off[:] = lift_off
            self._lift_t = lift_off
        self.any_lift_off = True in lift_off
        touch_down = (s0 and not p0, s1 and not p1, s2 and not p2, s3 and not p3)
        if touch_down != self._down_t:
            self.touch_down[:] = touch_down
            self._down_t = touch_down
        # standing with all four feet down before and after: the next standing update would
        # reproduce these flags (stance all set, no swing, no lift-off, no touch-down)
        self._settled = self.mode is GaitMode.STAND and p0 and p1 and p2 and p3

    def stance_with_contact(self, contact: BoolArray, out: BoolArray) -> BoolArray:
        """Scheduled stance, plus swing legs already in contact late in their swing.

        Args:
            contact: (4,) measured foot contacts.
            out: (4,) array to write into.

        Returns:
            ``out``: the legs to treat as stance this tick.
        """
        stance = self._stance_t
        if self.params.early_touchdown and self.mode is GaitMode.TROT:  # standing: all down
            late_phase = self.params.early_touchdown_phase
            s0, s1, s2, s3 = stance
            f0, f1, f2, f3 = self.swing_phase.tolist()
            c0, c1, c2, c3 = contact.tolist()
            stance = (
                s0 or (f0 > late_phase and c0), s1 or (f1 > late_phase and c1),
                s2 or (f2 > late_phase and c2), s3 or (f3 > late_phase and c3),
            )  # fmt: skip
        out[:] = stance
        self.contact_stance = stance
        return out
