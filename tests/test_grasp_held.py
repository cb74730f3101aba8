"""Sensing the grasp (sag_app.mission.held), its event log and the failure taxonomy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.events import EventEntry, EventLog, GraspEvent
from sag_app.mission.failure import Failure, classify_failure
from sag_app.mission.held import GraspHeld, sense_grasp
from sag_app.mission.params import MissionParams
from sag_app.robot.state import RobotState
from sag_app.vision.detector import Detection, DetectionStatus

P = MissionParams()
H, W = 480, 640
HOLDING = np.array([0.0338, 0.0338])  # pad opening on the bottle's body, measured [m]
SQUEEZE = np.array([-40.0, -40.0])  # the finger force limit [N]


def blob(t: float, fraction: float, depth: float) -> Detection:
    """A detection whose blob covers ``fraction`` of the image at ``depth`` [m]."""
    mask = np.zeros((H, W), np.uint8)
    mask.reshape(-1)[: int(fraction * H * W)] = 255
    area = int(np.count_nonzero(mask))
    status = DetectionStatus.TOO_CLOSE if depth < 0.15 else DetectionStatus.OK
    return Detection(
        t, status, (0, 0, W - 1, H - 1), area, True, depth=depth, mask=mask, image_px=H * W
    )


IN_HAND = blob(1.0, 0.56, 0.045)  # sag_bottle, the bottle between the pads


def test_held_needs_blocked_fingers_squeezing_and_the_object_seen_in_the_hand() -> None:
    assert sense_grasp(HOLDING, SQUEEZE, IN_HAND, 1.05, P).held
    on_air = sense_grasp(np.zeros(2), np.zeros(2), IN_HAND, 1.05, P)
    assert not on_air.fingers_blocked and not on_air.squeezing and not on_air.held
    opened = sense_grasp(np.full(2, 0.0425), np.zeros(2), IN_HAND, 1.05, P)
    assert not opened.fingers_blocked and not opened.held
    weak = sense_grasp(HOLDING, np.array([-40.0, -5.0]), IN_HAND, 1.05, P)
    assert weak.fingers_blocked and not weak.squeezing and not weak.held
    # a finger stuck open, its pad pushed in: it pulls open (measured +15 N), it holds nothing
    stuck = sense_grasp(HOLDING, np.array([15.5, -40.0]), IN_HAND, 1.05, P)
    assert stuck.fingers_blocked and not stuck.squeezing and not stuck.held


@pytest.mark.parametrize(
    ("detection", "now"),
    [
        (None, 1.0),
        (IN_HAND, 1.5),  # stale frame
        (blob(1.0, 0.56, 0.60), 1.0),  # far: the bottle stayed behind, the hand lifted
        (blob(1.0, 0.05, 0.30), 1.0),  # the object located beyond the hand: it slipped out
    ],
)
def test_held_is_not_believed_when_the_camera_disagrees(
    detection: Detection | None, now: float
) -> None:
    reading = sense_grasp(HOLDING, SQUEEZE, detection, now, P)
    assert reading.fingers_blocked and reading.squeezing
    assert not reading.camera_agrees and not reading.held


@pytest.mark.parametrize(
    "detection",
    [
        Detection(1.0, DetectionStatus.NO_BLOB, image_px=H * W),  # a mug below the view
        blob(1.0, 0.007, 0.045),  # only the edge of its handle, too close to locate
        Detection(1.0, DetectionStatus.NO_DEPTH, (0, 0, 99, 99), 10_000, image_px=H * W),
    ],
)
def test_a_short_object_held_from_above_out_of_the_cameras_view_is_believed(
    detection: Detection,
) -> None:
    """The camera, 5.75 cm off the gripper's axis, sees nothing of a mug held from above
    (room sweep): nothing located away from the hand is no contradiction."""
    reading = sense_grasp(HOLDING, SQUEEZE, detection, 1.05, P)
    assert reading.camera_agrees and reading.held


def context(opening: np.ndarray, force: np.ndarray, detection: Detection | None) -> MissionContext:
    q = np.zeros(9)
    q[6], q[7:9] = 1.0, opening
    geometry = ArmGeometry(np.zeros(3), np.array([0, 1, 2]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(P, geometry)
    ctx.state = RobotState(1.0, q, np.zeros(8), np.zeros(0), np.zeros(4, bool), force)
    if detection is not None:
        ctx.tracker.update(detection)
    return ctx


def test_grasp_held_leaf_reads_the_snapshot_and_logs_misses_holds_and_drops() -> None:
    ctx = context(np.zeros(2), np.zeros(2), IN_HAND)
    verify = GraspHeld("grasp_held", on_loss=GraspEvent.MISSED)
    guard = GraspHeld("still_held")
    for leaf in (verify, guard):
        leaf.setup(mission=ctx)
    assert verify.update() == Status.FAILURE
    ctx.blocked_reaches = 2  # two reaches halted short of it before this one
    ctx.state = context(HOLDING, SQUEEZE, IN_HAND).state
    assert verify.update() == Status.SUCCESS
    assert ctx.blocked_reaches == 0  # held: the next reach comes straight again
    assert guard.update() == Status.SUCCESS  # the same hold: one HELD event
    ctx.state = context(np.zeros(2), np.zeros(2), IN_HAND).state
    assert guard.update() == Status.FAILURE
    kinds = [e.kind for e in ctx.events.entries]
    assert kinds == [GraspEvent.MISSED, GraspEvent.HELD, GraspEvent.DROPPED]


def test_a_drop_without_a_hold_is_a_miss() -> None:
    ctx = context(np.zeros(2), np.zeros(2), None)
    guard = GraspHeld("still_held")
    guard.setup(mission=ctx)
    assert guard.update() == Status.FAILURE
    assert ctx.events.last is GraspEvent.MISSED


def phases(*spec: tuple[str, float]) -> list[dict[str, object]]:
    return [{"name": n, "t_start": t, "t_end": None} for n, t in spec]


def events(*spec: tuple[float, GraspEvent]) -> list[EventEntry]:
    log = EventLog()
    for t, kind in spec:
        log.record(t, kind)
    return log.entries


SAG = phases(("Search", 0.0), ("Approach", 6.0), ("Grasp", 18.0), ("Finish", 29.0))
HELD, MISSED, DROPPED = GraspEvent.HELD, GraspEvent.MISSED, GraspEvent.DROPPED
OUT_OF_REACH = GraspEvent.OUT_OF_REACH


@pytest.mark.parametrize(
    ("success", "fell", "log", "sensed", "want"),
    [
        (True, False, SAG, events((29.0, HELD)), None),
        (False, True, SAG, events(), Failure.FELL),
        (False, False, phases(("Search", 0.0)), events(), Failure.NEVER_FOUND),
        (
            False,
            False,
            phases(("Search", 0.0), ("Approach", 6.0), ("Search", 9.0)),
            events(),
            Failure.LOST_IN_APPROACH,
        ),
        (
            False,
            False,
            phases(("Search", 0.0), ("Approach", 6.0), ("Grasp", 12.0)),
            events((20.0, MISSED), (30.0, MISSED)),
            Failure.GRASP_MISSED,
        ),
        (
            False,
            False,
            [*SAG, *phases(("Search", 35.0))],
            events((29.0, HELD), (34.0, DROPPED)),
            Failure.DROPPED,
        ),
        (
            False,
            False,
            [*SAG, *phases(("Approach", 35.0))],
            events((29.0, HELD)),
            Failure.DROPPED,  # carrying, then back to approaching: something was lost
        ),
        (  # stood out of the arm's reach each time: out of reach, not lost
            False,
            False,
            [*SAG[:3], *phases(("Search", 40.0))],
            events((20.0, OUT_OF_REACH), (30.0, OUT_OF_REACH)),
            Failure.OUT_OF_REACH,
        ),
        (  # out of reach, then a miss in that Grasp: the miss decides
            False,
            False,
            [*SAG[:3], *phases(("Search", 40.0))],
            events((20.0, OUT_OF_REACH), (30.0, MISSED)),
            Failure.GRASP_MISSED,
        ),
        (  # the Grasp's servoed part lost the object, no close: lost while approaching it
            False,
            False,
            [*SAG[:3], *phases(("Search", 20.0))],
            events(),
            Failure.LOST_IN_APPROACH,
        ),
        (False, False, SAG, events((29.0, HELD)), Failure.TIMEOUT),  # held, not 2 s yet
        (False, False, SAG[:2], events(), Failure.TIMEOUT),  # still walking at the end
        (  # a miss, then a hold that was cut short by the end of the run
            False,
            False,
            SAG,
            events((25.0, MISSED), (29.0, HELD)),
            Failure.TIMEOUT,
        ),
    ],
)
def test_failure_taxonomy(
    success: bool,
    fell: bool,
    log: list[dict[str, object]],
    sensed: list[EventEntry],
    want: Failure | None,
) -> None:
    assert classify_failure(success, fell, log, sensed) is want


STOPPED = [*SAG[:2], *phases(("SafeStop", 10.0))]  # the legs stopped while approaching


@pytest.mark.parametrize(
    ("success", "fell", "log", "sensed", "want"),
    [
        (False, False, STOPPED, events(), Failure.MOTOR_FAULT),
        (False, False, phases(("Search", 0.0), ("SafeStop", 3.0)), events(), Failure.MOTOR_FAULT),
        (  # carrying, not held 2 s yet
            False,
            False,
            [*SAG, *phases(("SafeStop", 30.0))],
            events((29.0, HELD)),
            Failure.MOTOR_FAULT,
        ),
        (False, True, STOPPED, events(), Failure.FELL),  # a fall is worse than a stop
        (True, False, SAG, events((29.0, HELD)), None),  # held 2 s before the legs stopped
    ],
)
def test_a_motor_that_stopped_the_legs_is_the_failure(
    success: bool,
    fell: bool,
    log: list[dict[str, object]],
    sensed: list[EventEntry],
    want: Failure | None,
) -> None:
    assert classify_failure(success, fell, log, sensed, motor_fault=True) is want


def test_back_off_moves_the_wrist_away_from_the_object_and_up() -> None:
    from sag_app.control.references import References, WristMode
    from sag_app.mission.recover import BACKOFF_RISE_M, BackOff

    ctx = context(HOLDING, SQUEEZE, IN_HAND)
    ctx.p_wr_h = np.array([0.6, 0.0, 0.5])
    target = np.array([2.0, 0.0, 0.3])  # a literal port value: straight ahead (world = H here)
    leaf = BackOff("back_off", target)  # type: ignore[arg-type]
    refs = References()
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    assert leaf.update() == Status.RUNNING
    want = np.array([0.6 - P.backoff, 0.0, 0.5 + BACKOFF_RISE_M])
    assert np.allclose(leaf._goal, want)
    assert refs.arm.wrist_mode is WristMode.HOLD


def test_look_for_object_succeeds_on_a_detection_newer_than_its_start() -> None:
    from sag_app.control.references import References
    from sag_app.mission.recover import LookForObject

    ctx = context(np.full(2, 0.0425), np.zeros(2), None)
    ctx.p_wr_h = np.array([0.6, 0.0, 0.5])
    leaf = LookForObject("reacquire", np.array([2.0, 0.0, 0.3]))  # type: ignore[arg-type]
    leaf.setup(mission=ctx, refs=References())
    ctx.tracker.update(Detection(0.5, DetectionStatus.OK, p_w=np.array([2.0, 0.0, 0.3])))
    leaf.initialise()  # at t = 1.0: the detection at 0.5 s is older
    assert leaf.update() == Status.RUNNING
    centred = {"x": 0.0, "y": 0.0, "p_w": np.array([2.0, 0.0, 0.3])}
    ctx.tracker.update(Detection(1.02, DetectionStatus.OK, **centred))  # type: ignore[arg-type]
    assert leaf.update() == Status.SUCCESS


def test_a_reach_halted_by_its_time_limit_is_a_missed_grasp() -> None:
    from sag_app.control.references import References
    from sag_app.mission.grasp import ReachGraspPose

    ctx = context(np.full(2, 0.0425), np.zeros(2), None)
    reach = ReachGraspPose("reach_open_loop", np.array([0.6, 0.0, 0.3]))  # type: ignore[arg-type]
    reach.setup(mission=ctx, refs=References())
    reach.tick_once()
    assert reach.status == Status.RUNNING
    reach.stop(Status.INVALID)  # the Timeout halts it
    assert ctx.events.last is GraspEvent.MISSED
    assert ctx.blocked_reaches == 1  # the next reach comes from another side
    reach.tick_once()  # the next attempt's reach: planned anew
    assert reach._goal is not None
    wr, ee = reach._goal
    turned = math.degrees(math.atan2((ee - wr)[1], (ee - wr)[0]))
    assert turned == pytest.approx(P.reach_turns_deg[1], abs=1e-6)  # the line was along x
    done = ReachGraspPose("done", np.array([0.6, 0.0, 0.3]))  # type: ignore[arg-type]
    done.setup(mission=context(np.full(2, 0.0425), np.zeros(2), None), refs=References())
    done.status = Status.SUCCESS
    done.stop(Status.INVALID)  # a finished reach reset on re-entry is no miss
    assert done.ctx.events.last is None


def test_a_hand_prepared_too_low_over_the_support_lifts_before_the_reach() -> None:
    """The support's top at 0.60 m (a table), the hand dipped 12.7 deg with its end-effector
    2.6 cm over it, under its floor (the room sweep): the wrist point rises, wrist joints held,
    and the reach is planned only once the hand is over its floor."""
    import dataclasses

    from sag_app.control.references import References, WristMode
    from sag_app.mission.grasp import LIFT_SLACK_M, ReachGraspPose
    from sag_app.mission.sensed import grasp_floor

    ctx = context(np.full(2, 0.0425), np.zeros(2), None)
    ctx.arm = dataclasses.replace(ctx.arm, shoulder_b=np.array([0.0, 0.0, 0.5]))  # in reach
    base_z = float(ctx.base_pose()[0][2])
    ctx.tracker.low_z = 0.60
    dip = math.radians(12.7)
    ctx.p_ee_h = np.array([0.45, 0.0, 0.626 - base_z])
    ctx.p_wr_h = ctx.p_ee_h - P.wr_to_ee * np.array([math.cos(dip), 0.0, -math.sin(dip)])
    refs = References()
    reach = ReachGraspPose("reach_open_loop", np.array([0.75, 0.0, 0.66]))  # type: ignore[arg-type]
    reach.setup(mission=ctx, refs=refs)
    reach.tick_once()
    assert reach.status == Status.RUNNING and reach._goal is None
    floor_h = grasp_floor(0.60, dip) - base_z
    assert refs.arm.wrist_mode is WristMode.HOLD
    assert reach._lift is not None
    assert reach._lift[0][2] == pytest.approx(
        ctx.p_wr_h[2] + floor_h - ctx.p_ee_h[2] + LIFT_SLACK_M
    )
    ctx.p_ee_h = ctx.p_ee_h + np.array([0.0, 0.0, floor_h - ctx.p_ee_h[2] + 0.001])
    ctx.p_wr_h = ctx.p_ee_h - P.wr_to_ee * np.array([math.cos(dip), 0.0, -math.sin(dip)])
    reach.tick_once()
    assert reach._goal is not None and refs.arm.wrist_mode is WristMode.REACH


def test_a_box_is_reached_square_onto_a_face_through_a_stand_off() -> None:
    """A box whose faces the frames measured 20 deg off the line from the shoulder: the
    approach turns square onto the nearer face; the hand goes first to a point
    REACH_STANDOFF_M back along it, and only once there (at rest) straight in."""
    import dataclasses

    from sag_app.control.references import References
    from sag_app.mission.grasp import REACH_STANDOFF_M, ReachGraspPose
    from sag_app.sim.object_params import KIND_SHAPES

    def heading(reach: ReachGraspPose) -> float:
        wr, ee = reach._goal  # type: ignore[misc]
        return math.degrees(math.atan2((ee - wr)[1], (ee - wr)[0]))

    ctx = context(np.full(2, 0.0425), np.zeros(2), None)
    assert ctx.state is not None
    ctx.state.q[2] = 0.5  # standing: a grasp from the side
    ctx.kinds, ctx.target_kind = KIND_SHAPES, "box"
    ctx.object_face_yaw_w = math.radians(20.0)
    refs = References()
    reach = ReachGraspPose("reach_open_loop", np.array([0.6, 0.0, 0.3]))  # type: ignore[arg-type]
    reach.setup(mission=ctx, refs=refs)
    reach.tick_once()
    assert heading(reach) == pytest.approx(20.0, abs=1e-6)  # the line was along x
    assert reach._stand_off is not None
    wr, ee = reach._goal  # type: ignore[misc]
    u = (ee - wr) / np.linalg.norm(ee - wr)
    np.testing.assert_allclose(refs.arm.p_ee_h, ee - REACH_STANDOFF_M * u)
    for k in range(1, 4):  # at the stand-off and still: then the grasp pose
        ctx.state = dataclasses.replace(ctx.state, t=1.0 + 0.02 * k)
        ctx.p_ee_h = ee - REACH_STANDOFF_M * u
        reach.tick_once()
    assert reach._stand_off is None and reach.status == Status.RUNNING
    np.testing.assert_allclose(refs.arm.p_ee_h, ee)
    ctx.target_kind = "bottle"  # no faces: the line from the shoulder, no stand-off
    bottle = ReachGraspPose("reach_open_loop", np.array([0.6, 0.0, 0.3]))  # type: ignore[arg-type]
    bottle.setup(mission=ctx, refs=References())
    bottle.tick_once()
    assert heading(bottle) == pytest.approx(0.0, abs=1e-6) and bottle._stand_off is None


def test_the_reach_ends_only_once_the_hand_has_come_to_rest() -> None:
    """On target is not enough: a hand still moving when the pads close leaves the object where
    they meet it (off the pads' centre); the reach waits until it is below the settle speed."""
    import dataclasses

    from sag_app.control.references import References
    from sag_app.mission.grasp import ReachGraspPose

    ctx = context(np.full(2, 0.0425), np.zeros(2), None)
    reach = ReachGraspPose("reach_open_loop", np.array([0.6, 0.0, 0.3]))  # type: ignore[arg-type]
    reach.setup(mission=ctx, refs=References())
    reach.tick_once()
    assert reach._goal is not None
    goal = reach._goal[1]
    along = np.array([1.0, 0.0, 0.0])
    statuses = []
    for k in range(1, 80):  # 20 ms ticks: 1.58 s
        ctx.state = dataclasses.replace(ctx.state, t=1.0 + 0.02 * k)
        moving = k < 60  # at 0.25 m/s through the goal's 2.5 cm tolerance, then still
        ctx.p_ee_h = goal + along * (0.005 * (k - 60) if moving else 0.0)
        reach.tick_once()
        statuses.append(reach.status)
    assert statuses.index(Status.SUCCESS) == 60  # k = 61: the first tick at rest (k = 55 on:
    # within tolerance, but moving)


@pytest.mark.parametrize(
    ("touch", "expected"), [("distractor", Failure.WRONG_OBJECT), ("obstacle", Failure.COLLIDED)]
)
def test_touching_an_obstacle_fails_the_run_even_after_a_grasp(
    touch: str, expected: Failure
) -> None:
    """The hand on a distractor is a wrong object, any body on an obstacle (the hand on the
    object's own table too) a collision: both fail the run, whatever was lifted."""
    phases = [{"name": "Search", "t_start": 0.0, "t_end": 1.0},
              {"name": "Approach", "t_start": 1.0, "t_end": None}]  # fmt: skip
    assert classify_failure(True, False, phases, [], obstacle_touch=touch) is expected
    assert classify_failure(True, False, phases, []) is None


def test_a_grasp_pose_beyond_the_stretched_arm_is_not_reached_for() -> None:
    """An object estimate out of the arm's reach (the room sweep: 0.4 m beyond it after a
    first reach moved it): the reach fails at once, an out-of-reach attempt, no REACH written."""
    import dataclasses

    from sag_app.control.references import References, WristMode
    from sag_app.mission.grasp import ReachGraspPose

    ctx = context(np.full(2, 0.0425), np.zeros(2), None)
    ctx.arm = dataclasses.replace(ctx.arm, shoulder_b=np.array([0.35, 0.0, 0.5]))  # the robot's
    refs = References()
    far = ReachGraspPose("reach_open_loop", np.array([1.6, 0.0, 0.45]))  # type: ignore[arg-type]
    far.setup(mission=ctx, refs=refs)
    far.tick_once()
    assert far.status == Status.FAILURE and far._goal is None
    assert refs.arm.wrist_mode is not WristMode.REACH
    assert ctx.events.last is GraspEvent.OUT_OF_REACH
    near = ReachGraspPose("reach_open_loop", np.array([1.25, 0.0, 0.45]))  # type: ignore[arg-type]
    near.setup(mission=ctx, refs=refs)
    near.tick_once()  # its wrist point 0.29 m back, 0.61 m out: within reach
    assert near.status == Status.RUNNING and refs.arm.wrist_mode is WristMode.REACH
