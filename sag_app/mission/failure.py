"""Why a mission run failed (``failure`` in metrics.json), from what the run logged.

Inputs: the ground-truth outcome (``success`` of the grasp monitor, ``fell``), whether the legs
stopped for a motor (``gait_stopped``: the torque monitor latched), the phase log (``phases``:
Search, Approach, Grasp, Finish, SafeStop in time order) and the grasp events the tree sensed
(``grasp_events``: held, missed, dropped). The rules, first match wins:

1. the hand touched a distractor (one of ``world.objects`` other than the target) →
   ``wrong_object``; any robot body, the hand included, touched one of ``world.obstacles``
   (the target's own table or shelf among them) or a distractor → ``collided`` (ground
   truth: even a run that then lifted the object fails).
2. ``success`` → None.
3. the robot fell → ``fell``.
4. the legs stopped for a motor that fell short → ``motor_fault`` (the tree's guard then
   folds the arm and fails the mission: ``trees/sag.xml``, SafeStop).
5. no phase after Search (the object was never seen long enough to approach) →
   ``never_found``.
6. the last *loss* decides, if nothing was held after it. Losses are the sensed ``missed``
   (→ ``grasp_missed``; also logged when the open-loop reach is halted by its time limit),
   ``out_of_reach`` (→ ``out_of_reach``: the map stood the walk into the workspace, or the
   planned wrist point lay, where the grasp is beyond the arm) and ``dropped`` (→
   ``dropped``), and every step back of the phase log to an earlier phase: out of Approach →
   ``lost_in_approach``; out of Grasp → ``grasp_missed`` if a miss was logged in that Grasp,
   else ``out_of_reach`` if that was, else ``lost_in_approach`` (the object was lost while
   the servoed part of the Grasp walked and pitched towards it); out of Finish (carrying) →
   ``dropped``.
7. otherwise (no loss, or held at the end) the run ran out of time → ``timeout``.

An exhausted mission (tree FAILURE) and one still running at the end are classified alike: by
what went wrong last.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence

from sag_app.mission.events import EventEntry, GraspEvent
from sag_app.mission.phases import PHASE_ORDER


class Failure(enum.Enum):
    """The failure taxonomy of a mission run."""

    NEVER_FOUND = "never_found"
    LOST_IN_APPROACH = "lost_in_approach"
    GRASP_MISSED = "grasp_missed"
    OUT_OF_REACH = "out_of_reach"
    DROPPED = "dropped"
    TIMEOUT = "timeout"
    FELL = "fell"
    MOTOR_FAULT = "motor_fault"
    WRONG_OBJECT = "wrong_object"
    COLLIDED = "collided"


Loss = tuple[float, Failure]


def classify_failure(
    success: bool,
    fell: bool,
    phases: Sequence[Mapping[str, object]],
    events: Sequence[EventEntry],
    *,
    motor_fault: bool = False,
    obstacle_touch: str | None = None,
) -> Failure | None:
    """The failure of a run, by the rules of this module (None on success); ``motor_fault``:
    the legs stopped for a motor (``gait_stopped`` in metrics.json); ``obstacle_touch``: what
    the robot touched (``"distractor"``: the hand on a distractor; ``"obstacle"``: anything
    else), or None."""
    if obstacle_touch is not None:
        return Failure.WRONG_OBJECT if obstacle_touch == "distractor" else Failure.COLLIDED
    if success:
        return None
    if fell:
        return Failure.FELL
    if motor_fault:
        return Failure.MOTOR_FAULT
    names = [str(p["name"]) for p in phases]
    if not any(n != "Search" for n in names):
        return Failure.NEVER_FOUND
    losses = sorted(_phase_losses(phases, events) + _event_losses(events), key=lambda x: x[0])
    held = [e.t for e in events if e.kind is GraspEvent.HELD]
    if losses and (not held or losses[-1][0] >= held[-1]):
        return losses[-1][1]
    return Failure.TIMEOUT


def _event_losses(events: Sequence[EventEntry]) -> list[Loss]:
    kinds = {
        GraspEvent.MISSED: Failure.GRASP_MISSED,
        GraspEvent.DROPPED: Failure.DROPPED,
        GraspEvent.OUT_OF_REACH: Failure.OUT_OF_REACH,
    }
    return [(e.t, kinds[e.kind]) for e in events if e.kind in kinds]


def _phase_losses(
    phases: Sequence[Mapping[str, object]], events: Sequence[EventEntry]
) -> list[Loss]:
    """A loss at every step back of the phase log to an earlier phase."""
    out: list[Loss] = []
    for prev, nxt in zip(phases, phases[1:], strict=False):
        a, b = str(prev["name"]), str(nxt["name"])
        if a not in PHASE_ORDER or b not in PHASE_ORDER:
            continue
        if PHASE_ORDER.index(b) >= PHASE_ORDER.index(a):
            continue
        t = _start(nxt)
        out.append((t, _loss_in(a, _start(prev), t, events)))
    return out


def _start(phase: Mapping[str, object]) -> float:
    return float(phase["t_start"])  # type: ignore[arg-type]


def _loss_in(phase: str, t0: float, t1: float, events: Sequence[EventEntry]) -> Failure:
    if phase == "Approach":
        return Failure.LOST_IN_APPROACH
    if phase == "Finish":
        return Failure.DROPPED
    logged = {e.kind for e in events if t0 <= e.t <= t1}
    if GraspEvent.MISSED in logged:
        return Failure.GRASP_MISSED
    return Failure.OUT_OF_REACH if GraspEvent.OUT_OF_REACH in logged else Failure.LOST_IN_APPROACH
