"""Is the object in the hand? Sensed as a real robot senses it, never from the contact list.

Three cues, all required (:func:`sense_grasp`):

* **fingers blocked**: both finger slides stopped between ``held_min_opening`` and
  ``held_max_opening`` [m] (closed on air they reach 0; open they sit at 0.0425);
* **squeezing**: both finger actuators push *closed* with at least ``held_min_force`` [N]
  (MuJoCo's ``actuator_force``, a gripper's motor current, negative closing; 0 N once the pads
  have closed on nothing, -40 N, the force limit, while they squeeze a bottle). A finger stuck
  open, its pad pushed in by the object the other finger presses against it, reads a force
  the other way (+14-16 N, measured in sag_bottle with ``finger_stuck`` on the left finger):
  that finger holds nothing, it is in the way;
* **the camera agrees**: the newest camera frame (at most ``held_frame_age_s`` old) does not
  show the target away from the hand, located beyond ``held_max_depth`` [m]. The camera rides
  on the hand, so an object that moves with the hand while it lifts stays where it was in
  the image, this close: a bottle held on its body covers 56-63 % of the image at 4.2-4.6 cm
  (``sag_bottle``, status ``too_close``: too close to locate, close enough to tell). One that
  slips out, or stayed on its support while the hand lifted, recedes and is located farther.
  A short object held from above (a mug) lies below the camera's field of view, 5.75 cm off
  the gripper's axis: the frame shows none of it, or only its handle's edge (the room sweep),
  and that is no contradiction. Without a fresh frame nothing is believed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from py_trees.common import Status

from sag_app.mission.events import GraspEvent
from sag_app.mission.leaf import MissionLeaf
from sag_app.mission.params import MissionParams
from sag_app.vision.detector import Detection, DetectionStatus

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class GraspReading:
    """The three cues of one check, and their conjunction."""

    fingers_blocked: bool
    squeezing: bool
    camera_agrees: bool

    @property
    def held(self) -> bool:
        """All cues agree: the object is in the hand."""
        return self.fingers_blocked and self.squeezing and self.camera_agrees


def fingers_blocked(opening_m: FloatArray, p: MissionParams) -> bool:
    """Both pads stopped by something: opening [m] (2,) inside the held band."""
    return bool(np.all((opening_m > p.held_min_opening) & (opening_m < p.held_max_opening)))


def squeezing(force_n: FloatArray, p: MissionParams) -> bool:
    """Both finger actuators push closed (negative) with at least ``held_min_force`` [N] (2,)."""
    return bool(np.all(force_n <= -p.held_min_force))


def camera_agrees(detection: Detection | None, now: float, p: MissionParams) -> bool:
    """The newest frame is fresh and does not locate the target away from the hand (beyond
    ``held_max_depth``): it shows it between the fingers, too close to locate, or not at all."""
    if detection is None or now - detection.t > p.held_frame_age_s:
        return False
    located = detection.status is DetectionStatus.OK and np.isfinite(detection.depth)
    return not (located and detection.depth > p.held_max_depth)


def sense_grasp(
    opening_m: FloatArray,
    force_n: FloatArray,
    detection: Detection | None,
    now: float,
    p: MissionParams,
) -> GraspReading:
    """All three cues at time ``now`` [s]."""
    return GraspReading(
        fingers_blocked(opening_m, p), squeezing(force_n, p), camera_agrees(detection, now, p)
    )


class GraspHeld(MissionLeaf):
    """Condition: the object is in the hand (:func:`sense_grasp`).

    A FAILURE is recorded in the mission's event log as ``on_loss`` (MISSED after a close,
    DROPPED while carrying; a DROPPED with no HELD before it is a MISSED), a SUCCESS as HELD.
    """

    def __init__(self, name: str, on_loss: GraspEvent = GraspEvent.DROPPED) -> None:
        super().__init__(name)
        if on_loss not in (GraspEvent.MISSED, GraspEvent.DROPPED):
            raise ValueError("on_loss must be missed or dropped")
        self.on_loss = on_loss
        self.reading: GraspReading | None = None

    def update(self) -> Status:
        """SUCCESS while held, else FAILURE."""
        ctx = self.ctx
        assert ctx.state is not None
        opening = ctx.state.q[ctx.arm.finger_q]
        self.reading = sense_grasp(
            opening, ctx.state.finger_force, ctx.tracker.latest, ctx.now, ctx.params
        )
        held = self.reading.held
        if held:
            ctx.blocked_reaches = 0
        ctx.events.record(ctx.now, GraspEvent.HELD if held else self._loss(ctx.events.last))
        self.feedback_message = str(self.reading)
        return Status.SUCCESS if held else Status.FAILURE

    def _loss(self, last: GraspEvent | None) -> GraspEvent:
        if self.on_loss is GraspEvent.DROPPED and last is not GraspEvent.HELD:
            return GraspEvent.MISSED
        return self.on_loss
