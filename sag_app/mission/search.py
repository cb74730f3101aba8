"""Search (paper Sec. III-A): home, wrist arc to A and B with backward end-effector scans, turn.

Every leaf here is a timed trajectory: it writes the reference of the current time in each
``update()`` and succeeds at the end of its path (the reactive parent stops it as soon as the
object is seen).
"""

from __future__ import annotations

import enum
import math
from dataclasses import replace

import numpy as np
from py_trees.common import Status

from sag_app.control.references import WristMode
from sag_app.mission.geometry import pointing_target
from sag_app.mission.held import fingers_blocked, squeezing
from sag_app.mission.leaf import MissionLeaf
from sag_app.mission.params import SearchLaw
from sag_app.mission.reference_owner import ReferencePart
from sag_app.mission.sensed import lift_for_grasp_height
from sag_app.robot.frames import wrap_angle

SETTLE_S = 0.6  # hold the end point this long before succeeding [s]


class Side(enum.Enum):
    """The two limit points of the wrist's search arc: A on the left, B on the right."""

    A = "A"
    B = "B"

    @property
    def sign(self) -> float:
        """+1 for A (left), -1 for B (right)."""
        return 1.0 if self is Side.A else -1.0


class Posture(enum.Enum):
    """Named arm postures."""

    HOME = "home"  # wrist point at the front of the search circle, camera ahead and down
    CARRY = "carry"  # object lifted, held close above the trunk front
    HOLD = "hold"  # stay where the arm is, no payload feed-forward (before letting go)
    FOLD = "fold"  # HOME's reference, the payload fed forward if the hand holds (a safe stop)


LOOK_DISTANCE_M = 2.5  # the virtual point the camera looks at while searching [m]


class ArmLeaf(MissionLeaf):
    """A Search leaf that steers the camera (``mission.search_law``).

    ``look_at`` (shipped): the look-at law on the wrist joints, see
    :mod:`sag_app.control.look_at`. ``eq7`` (the paper, Sec. III-A): the end-effector Cartesian
    impedance of eq. 7 to the point ``wr_to_ee`` from the (rate-limited) wrist-point reference
    along the azimuth and depression; J7, which does not move the end-effector, is held by the
    null-space spring at its angle when the leaf started.
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._q_null = np.zeros(3)

    def initialise(self) -> None:
        """Latch the wrist joints (eq. 7's null-space posture)."""
        super().initialise()
        self._q_null = self.ctx.q_wrist()

    def look(self, wr: np.ndarray, azimuth: float, depression_deg: float) -> None:
        """Wrist point ``wr``; camera towards azimuth / depression (H)."""
        depression = math.radians(depression_deg)
        if self.ctx.params.search_law is SearchLaw.EQ7:
            self.write_arm(wr, WristMode.CARTESIAN, q_wr_d=self._q_null)
            arm = self.owner.read(ReferencePart.ARM)
            p_ee = pointing_target(arm.p_wr_h, azimuth, depression, self.ctx.params.wr_to_ee)
            self.owner.write(ReferencePart.ARM, replace(arm, p_ee_h=p_ee, v_ee_h=np.zeros(3)))
            return
        self.write_look(wr, pointing_target(wr, azimuth, depression, LOOK_DISTANCE_M))


class ArmPosture(ArmLeaf):
    """Arm to a named posture; the base stands still. SUCCESS once the wrist point is there.

    HOME: the search-circle front, camera ahead and down.
    CARRY: the wrist point raised straight up by ``lift`` from where it is, wrist joints held,
    the expected payload's weight fed forward at the EE (the gripper keeps its reference, so a
    grasped object stays grasped). SUCCESS once lifted (:meth:`_lifted`).
    HOLD: the wrist point and the wrist joints held where they are, the reference shaping
    restarted from the measured wrist point and no feed-forward, so that opening the gripper
    next does not release a Shelbow spring stretched towards a lift or a payload's weight
    (measured: the hand sprang 0.35 m up and threw the bottle off the stool). SUCCESS after
    the settle time.
    FOLD (the safe stop, once the legs stopped for a motor): HOME's wrist point and camera, the
    expected payload's weight fed forward if the fingers are blocked and squeezing when it
    starts (:mod:`~sag_app.mission.held`'s cues of the hand; the gripper keeps its reference,
    so what it holds stays held). SUCCESS as HOME.
    """

    def __init__(self, name: str, posture: Posture) -> None:
        super().__init__(name)
        self.posture = posture
        self._target = np.zeros(3)
        self._q_wrist = np.zeros(3)
        self._lift = 0.0
        self._payload = False  # FOLD: the hand held something when it started

    def carry_lift(self) -> float:
        """``mission.lift``, or (none) from the measured end-effector's height above the
        shoulder at the start of the carry
        (:func:`~sag_app.mission.sensed.lift_for_grasp_height`)."""
        p = self.ctx.params
        if p.lift is not None:
            return p.lift
        dz = float(self.ctx.p_ee_h[2] - self.ctx.arm.shoulder_b[2])
        return lift_for_grasp_height(dz, p.lift_bounds)

    def initialise(self) -> None:
        """Fix the target of this posture."""
        super().initialise()
        if self.posture is Posture.CARRY:
            self._lift = self.carry_lift()
            self._target = self.ctx.p_wr_h + np.array([0.0, 0.0, self._lift])
            self._q_wrist = self.ctx.q_wrist()
        elif self.posture is Posture.HOLD:
            self.ctx.reset_wr_shaper()
            self._target = self.ctx.p_wr_h.copy()
            self._q_wrist = self.ctx.q_wrist()
        else:
            self._target = self.ctx.circle.point(0.0)
            self._payload = self.posture is Posture.FOLD and self._hand_holds()

    def _hand_holds(self) -> bool:
        """The fingers are blocked by something and squeeze it (the hand's own cues)."""
        ctx = self.ctx
        assert ctx.state is not None
        p, opening = ctx.params, ctx.state.q[ctx.arm.finger_q]
        return fingers_blocked(opening, p) and squeezing(ctx.state.finger_force, p)

    def update(self) -> Status:
        """Hold the posture; SUCCESS once reached and settled."""
        wr = self._target
        if self.posture is Posture.CARRY:
            speed = self.ctx.params.prepare_wr_speed
            weight = self.ctx.payload_weight_h()
            self.write_arm(wr, WristMode.HOLD, q_wr_d=self._q_wrist, speed=speed, f_ee_h=weight)
        elif self.posture is Posture.HOLD:
            self.write_arm(wr, WristMode.HOLD, q_wr_d=self._q_wrist)
        else:
            self.look(wr, 0.0, self.ctx.params.look_depression_deg)
            if self._payload:
                arm = self.owner.read(ReferencePart.ARM)
                weight = self.ctx.payload_weight_h()
                self.owner.write(ReferencePart.ARM, replace(arm, f_ee_h=weight))
        self.stand()
        if self.posture is Posture.CARRY:
            return Status.SUCCESS if self._lifted() else Status.RUNNING
        if self.posture is Posture.HOLD:
            return Status.SUCCESS if self.elapsed > SETTLE_S else Status.RUNNING
        close = np.linalg.norm(self.ctx.p_wr_h - wr) < 0.05
        return Status.SUCCESS if close and self.elapsed > SETTLE_S else Status.RUNNING

    def _lifted(self) -> bool:
        """CARRY is reached once its rate-limited reference has arrived (``lift`` at
        ``prepare_wr_speed``) and settled, and the wrist point rose at least half of ``lift``:
        an object heavier than ``payload_kg`` leaves the soft Shelbow spring (eq. 6) short of
        the reference, so a 5 cm tolerance on the position alone might never be met."""
        p, lift = self.ctx.params, self._lift
        travel_s = lift / p.prepare_wr_speed
        rise = self.ctx.p_wr_h[2] - (self._target[2] - lift)
        return self.elapsed > travel_s + SETTLE_S and rise >= 0.5 * lift


class WristArc(ArmLeaf):
    """Wrist point along the circle from where it is to A or B, camera looking radially out."""

    def __init__(self, name: str, to: Side) -> None:
        super().__init__(name)
        self.to = to
        self._from = 0.0

    def initialise(self) -> None:
        """Start from the wrist point's current angle on the circle."""
        super().initialise()
        self._from = self.ctx.circle.angle_towards(self.ctx.p_wr_h)

    def update(self) -> Status:
        """Follow the arc at ``arc_speed``; SUCCESS after the end point settled."""
        p, c = self.ctx.params, self.ctx.circle
        target = self.to.sign * c.limit
        span = wrap_angle(target - self._from)
        duration = abs(span) / p.arc_speed
        s = min(1.0, self.elapsed / duration) if duration > 0 else 1.0
        angle = self._from + s * span
        wr = c.point(angle)
        self.look(wr, angle, p.look_depression_deg)
        self.stand()
        return Status.SUCCESS if self.elapsed > duration + SETTLE_S else Status.RUNNING


class EndEffectorScan(ArmLeaf):
    """At A or B, the end-effector sweeps backwards around the wrist point and back again, once
    per depression angle (two circles), keeping the wrist point still."""

    def __init__(self, name: str, at: Side) -> None:
        super().__init__(name)
        self.at = at

    def update(self) -> Status:
        """Sweep; SUCCESS after the last circle."""
        p, c = self.ctx.params, self.ctx.circle
        side = self.at.sign
        base_angle = side * c.limit
        sweep = math.radians(p.scan_deg)
        leg = 2.0 * sweep / p.scan_speed  # out and back
        depressions = p.scan_depressions_deg
        k = min(int(self.elapsed // leg), len(depressions) - 1)
        phase = min(1.0, (self.elapsed - k * leg) / leg)
        azimuth = base_angle + side * sweep * math.sin(math.pi * phase)
        wr = c.point(base_angle)
        self.look(wr, azimuth, depressions[k])
        self.stand()
        return Status.SUCCESS if self.elapsed > leg * len(depressions) else Status.RUNNING


class TurnBase(MissionLeaf):
    """Trot in place to a heading ``angle_deg`` away from the heading at the start."""

    def __init__(self, name: str, angle_deg: float = 180.0) -> None:
        super().__init__(name)
        self.angle = math.radians(angle_deg)
        self._target = 0.0

    def initialise(self) -> None:
        """Fix the heading target."""
        super().initialise()
        self._target = wrap_angle(self.ctx.base_pose()[1] + self.angle)

    def update(self) -> Status:
        """SUCCESS within 5 degrees of the target."""
        self.trot(v_forward=0.0, v_lateral=0.0, heading=self._target)
        err = abs(wrap_angle(self.ctx.base_pose()[1] - self._target))
        return Status.SUCCESS if err < math.radians(5.0) else Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Drop the heading target, then the common release."""
        if self.owner.owns(ReferencePart.BASE):
            self.write_base(heading=None)
        super().terminate(new_status)
