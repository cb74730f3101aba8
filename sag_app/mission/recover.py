"""Recovery after a missed grasp (paper Sec. III-C does not fail; a real gripper does):
back the open hand off the object, then find the object again before the next attempt."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from sag_app.control.references import WristMode
from sag_app.mission.approach import TargetLeaf
from sag_app.mission.context import SIGHTING_CENTRE
from sag_app.mission.crouch import STAND_HEIGHT_M
from sag_app.mission.geometry import approach_unit
from sag_app.robot.frames import world_to_h, wrap_angle
from sag_app.tree.ports import BlackboardRef

#: the backed-off wrist point also rises this much, clear of the support [m]
BACKOFF_RISE_M = 0.05
#: the back-off counts as done this close to its goal [m]
BACKOFF_TOL_M = 0.04


class BackOff(TargetLeaf):
    """Wrist point back by ``backoff`` [m] horizontally away from the object and up by
    :data:`BACKOFF_RISE_M`, the wrist joints held (vision still too close to servo); the base
    stands. SUCCESS once there (settled)."""

    def __init__(self, name: str, target: BlackboardRef) -> None:
        super().__init__(name, target)
        self._goal = np.zeros(3)
        self._q_wrist = np.zeros(3)

    def initialise(self) -> None:
        """Fix the backed-off wrist point and the wrist joints from where they are."""
        super().initialise()
        u = approach_unit(self.ctx.arm.shoulder_b, self.object_h(), 0.0)
        self._goal = self.ctx.p_wr_h - self.ctx.params.backoff * u
        self._goal[2] += BACKOFF_RISE_M
        self._q_wrist = self.ctx.q_wrist()

    def update(self) -> Status:
        """Hold the goal; SUCCESS once reached."""
        self.write_arm(self._goal, WristMode.HOLD, q_wr_d=self._q_wrist)
        self.stand()
        self.write_base(height=STAND_HEIGHT_M)  # a crouched base stands up
        close = np.linalg.norm(self.ctx.p_wr_h - self._goal) < BACKOFF_TOL_M
        return Status.SUCCESS if self.held_for(bool(close)) else Status.RUNNING


#: the wrist joints return to the last sighting's posture at most this fast [rad/s]
RETURN_RATE = 1.0
#: ... and count as back there within this [rad] (max over J5..J7)
RETURN_TOL_RAD = 0.1
#: ... or once the reference has been there this long [s]
RETURN_SETTLE_S = 0.5
#: a sighting older than this is not returned to [s]
SIGHTING_MAX_AGE_S = 30.0


class LookForObject(TargetLeaf):
    """Re-acquire. First, return: the wrist point and the wrist joints go back, rate-limited
    (joint impedance, eq. 8), to where they were when the camera last saw the object near the
    image centre (:class:`~sag_app.mission.context.Sighting`; continuous joints by the nearest
    equivalent angle). Then look: the look-at servo points the camera at the last estimate
    ``target`` from there. The return matters after a reach: the open-loop reach may leave the
    wrist at its J6 limit with the camera turned away, where the look-at law alone is stuck
    (measured in ``sag_behind``: J6 at -2.09 rad, the camera 150 deg off the object for the
    whole 4 s re-acquire). The wrist point goes back to the sighting's horizontally, but no
    lower than the back-off left it: the sighting's posture, taken from the prepared point,
    with the look-at's wrist law lowered the fingers onto the top of the 1.09 m table a box
    stood on (the room sweep's seed 44, a finger on the table at 36.2 s). Without a
    recent sighting, or with ``return_to_sighting`` false (the look-at alone, as before), it
    only looks, from where it is.

    The look-at follows the tracker's newest estimate. SUCCESS at the first detection made
    after this leaf started near the image centre (the estimate is then fresh). Bound it with a
    ``Timeout``.
    """

    def __init__(self, name: str, target: BlackboardRef, return_to_sighting: bool = True) -> None:
        super().__init__(name, target)
        self.return_to_sighting = return_to_sighting
        self._wr = np.zeros(3)
        self._q_goal: np.ndarray | None = None
        self._q_cmd = np.zeros(3)
        self._t_cmd = 0.0
        self._arrived_t: float | None = None

    def initialise(self) -> None:
        """Plan the return to the last sighting, or hold the wrist point where it is."""
        super().initialise()
        ctx = self.ctx
        self._wr = ctx.p_wr_h.copy()
        self._q_goal, self._arrived_t = None, None
        s = ctx.sighting
        if not self.return_to_sighting or s is None or ctx.now - s.t > SIGHTING_MAX_AGE_S:
            return
        q = ctx.q_wrist()
        goal = np.array(s.q_wr, dtype=float)
        turns = np.asarray(ctx.arm.wrist_continuous, dtype=bool)
        goal[turns] = q[turns] + wrap_angle(goal[turns] - q[turns])
        self._wr, self._q_goal = np.array(s.p_wr_h, dtype=float), goal
        self._wr[2] = max(self._wr[2], float(ctx.p_wr_h[2]))  # never back down: see the doc
        self._q_cmd, self._t_cmd = q, ctx.now

    def update(self) -> Status:
        """Return, then look; SUCCESS once seen again near the image centre."""
        if self._returning():
            self.write_arm(self._wr, WristMode.HOLD, q_wr_d=self._step_q())
        else:
            self.write_look(self._wr, self._estimate_h())
        self.stand()
        return Status.SUCCESS if self._seen_centred() else Status.RUNNING

    def _estimate_h(self) -> np.ndarray:
        """The newest estimate in H: the tracker's (fed by the detections made while looking),
        else the ``target`` port's."""
        p_w = self.ctx.tracker.p_w
        if p_w is None:
            return self.object_h()
        p_base, yaw = self.ctx.base_pose()
        return world_to_h(p_w, p_base, yaw)

    def _seen_centred(self) -> bool:
        """A detection made after this leaf started, within :data:`SIGHTING_CENTRE` of the
        image centre: the Grasp's servo then starts with the object well in view (measured in
        ``sag_behind``: succeeding at a first detection at the image edge, x = 0.42, the next
        preparation lost the object within a second)."""
        tracker = self.ctx.tracker
        det = tracker.latest
        if det is None or tracker.last_seen_t <= self.t_start or det.t != tracker.last_seen_t:
            return False
        return max(abs(det.x), abs(det.y)) <= SIGHTING_CENTRE

    def _returning(self) -> bool:
        """Still on the way back to the sighting's posture; it ends for good once the joints
        are there, or :data:`RETURN_SETTLE_S` after the reference arrived (a joint held off)."""
        if self._q_goal is None:
            return False
        err = float(np.max(np.abs(self.ctx.q_wrist() - self._q_goal)))
        arrived = bool(np.array_equal(self._q_cmd, self._q_goal))
        if arrived and self._arrived_t is None:
            self._arrived_t = self.ctx.now
        late = self._arrived_t is not None and self.ctx.now - self._arrived_t > RETURN_SETTLE_S
        if err < RETURN_TOL_RAD or late:
            self._q_goal = None
            return False
        return True

    def _step_q(self) -> np.ndarray:
        """The joint reference moved towards the goal at :data:`RETURN_RATE`."""
        assert self._q_goal is not None
        dt, self._t_cmd = max(0.0, self.ctx.now - self._t_cmd), self.ctx.now
        step = self._q_goal - self._q_cmd
        largest = float(np.max(np.abs(step)))
        if largest > RETURN_RATE * dt:
            step *= RETURN_RATE * dt / largest
        self._q_cmd = self._q_cmd + step
        return self._q_cmd.copy()
