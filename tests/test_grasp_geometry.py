"""The grasp's geometry (paper III-C) over the seat range, and the still-camera grasp pose."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from py_trees.common import Status

from sag_app.control.references import References
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.geometry import (
    ARM_FOLD_M,
    ARM_REACH_M,
    approach_unit,
    clear_of_trunk,
    grasp_dip,
    grasp_distance,
    grasp_pitch,
    prepare_point,
    rot_y_t,
    rot_y_v,
)
from sag_app.mission.grasp import ComputeGraspPose
from sag_app.mission.params import MissionParams
from sag_app.robot.state import RobotState
from sag_app.tree.ports import BlackboardRef
from sag_app.vision.detector import Detection, DetectionStatus

P = MissionParams()
SHOULDER_B = np.array([0.35, 0.0, 0.495])  # J2 in the base frame of models/robot.xml [m]
BASE_HEIGHT = 0.5


def grasp_z_h(seat: float) -> float:
    """Grasp height in H for a bottle on a seat: the detected centre (~seat + 0.11 m) less
    ``grasp_below_centre``."""
    return seat + 0.11 - P.grasp_below_centre - BASE_HEIGHT


# --- the legs' pitch limit (HR2-XML numbers, shared/robot_facts.md 1.3, 1.5, 1.6) ----------
THIGH, SHANK, FOOT_R, HIP_X = 0.363, 0.38, 0.032, 0.4042
HFE_RANGE, KFE_RANGE = (0.261799, 2.181662), (-2.770012, -0.669857)
FOOT_X = {"front": 0.4175, "rear": -0.3909}  # the standing feet, base at the origin [m]


def leg_angles(height: float, pitch: float, leg: str) -> tuple[float, float]:
    """HFE, KFE [rad] of a standing leg (foot fixed on the floor) under a pitched base."""
    sx = HIP_X if leg == "front" else -HIP_X
    hip = np.array([sx * math.cos(pitch), 0.0, height - sx * math.sin(pitch)])
    foot_b = rot_y_t(np.array([FOOT_X[leg], 0.0, FOOT_R]) - hip, pitch)
    length = math.hypot(foot_b[0], foot_b[2])
    kfe = -math.acos((length**2 - THIGH**2 - SHANK**2) / (2 * THIGH * SHANK))
    beta = math.acos((THIGH**2 + length**2 - SHANK**2) / (2 * THIGH * length))
    return math.atan2(-foot_b[0], -foot_b[2]) + beta, kfe


def within(q: tuple[float, float]) -> bool:
    return HFE_RANGE[0] <= q[0] <= HFE_RANGE[1] and KFE_RANGE[0] <= q[1] <= KFE_RANGE[1]


def test_the_pitch_limit_is_what_the_standing_legs_allow() -> None:
    home = leg_angles(BASE_HEIGHT, 0.0, "front")
    assert home == pytest.approx((0.9, -1.8), abs=0.03)  # home stance (0.494 m there)
    for leg in ("front", "rear"):
        assert within(leg_angles(BASE_HEIGHT, P.pitch_limit, leg))
    assert leg_angles(BASE_HEIGHT, P.pitch_limit, "rear")[0] > HFE_RANGE[0] + 0.1  # margin
    assert not within(leg_angles(BASE_HEIGHT, 0.44, "rear"))  # the rear HFE's limit


def test_pitch_rotations_are_inverse_and_nose_down_is_positive() -> None:
    p = np.array([0.4, 0.1, 0.2])
    np.testing.assert_allclose(rot_y_v(rot_y_t(p, 0.3), 0.3), p)
    nose = rot_y_v(np.array([1.0, 0.0, 0.0]), 0.3)  # the base's x axis in H
    assert nose[2] == pytest.approx(-math.sin(0.3))


@pytest.mark.parametrize("seat", [0.3, 0.35, 0.45, 0.55, 0.7, 0.9])
def test_the_paper_grasp_reaches_every_seat_height_within_the_pitch_limit(seat: float) -> None:
    """Walk to grasp_distance, pitch by eq. 14 (clamped), wrist point at the object's height:
    clear of the trunk, within the arm's reach, no dip needed from 0.3 to 0.9 m."""
    z = grasp_z_h(seat)
    d = grasp_distance(SHOULDER_B, z, P.wr_to_ee, P.grasp_wr_reach, 1.0, P.pitch_limit)
    pitch = grasp_pitch(np.array([d, 0.0, z - SHOULDER_B[2]]), 1.0, P.pitch_limit)
    assert 0.0 <= pitch <= P.pitch_limit
    shoulder = rot_y_v(SHOULDER_B, pitch)
    obj = np.array([SHOULDER_B[0] + d, 0.0, z])
    assert grasp_dip(obj, shoulder, pitch, P.wr_to_ee, 0.0, math.radians(45)) == 0.0
    wr = obj - P.wr_to_ee * approach_unit(shoulder, obj, 0.0)
    assert wr[2] == pytest.approx(z)  # the wrist point at the object's height
    assert clear_of_trunk(wr, pitch)
    assert np.linalg.norm(wr - shoulder) == pytest.approx(P.grasp_wr_reach, abs=0.01)
    watch = prepare_point(obj, shoulder, pitch, P.wr_to_ee, P.camera_standoff, P.min_standoff)
    assert clear_of_trunk(watch, pitch)
    assert np.linalg.norm(watch - shoulder) >= ARM_FOLD_M


def test_a_low_seat_level_base_cannot_take_the_paper_grasp_and_dips() -> None:
    """Seat 0.3 m, base level, object 0.62 m from the shoulder: the wrist point at the object's
    height is 0.69 m from the shoulder, inside the trunk's front; the least dip that works."""
    z = grasp_z_h(0.3)
    obj = np.array([SHOULDER_B[0] + 0.62, 0.0, z])
    wr = obj - P.wr_to_ee * approach_unit(SHOULDER_B, obj, 0.0)
    assert not clear_of_trunk(wr, 0.0) or np.linalg.norm(wr - SHOULDER_B) > ARM_REACH_M
    dip = grasp_dip(obj, SHOULDER_B, 0.0, P.wr_to_ee, 0.0, math.radians(45))
    assert 0.0 < dip < math.radians(45)
    wr = obj - P.wr_to_ee * approach_unit(SHOULDER_B, obj, dip)
    assert clear_of_trunk(wr, 0.0) and np.linalg.norm(wr - SHOULDER_B) <= ARM_REACH_M
    shallower = obj - P.wr_to_ee * approach_unit(SHOULDER_B, obj, dip - math.radians(5))
    assert not (
        clear_of_trunk(shallower, 0.0)
        and ARM_FOLD_M <= np.linalg.norm(shallower - SHOULDER_B) <= ARM_REACH_M
    )


@pytest.mark.parametrize("turn_deg", [45.0, -45.0, 30.0])
def test_a_turned_approach_comes_from_another_side_at_the_same_dip(turn_deg: float) -> None:
    """The approach turned about the vertical through the object: the same dip, its horizontal
    part turned counter-clockwise by the turn, the pads' closing line (horizontal, across the
    approach) turned with it; no turn is the line from the shoulder, bit for bit."""
    obj = np.array([SHOULDER_B[0] + 0.6, 0.2, grasp_z_h(0.5)])
    dip, turn = math.radians(30.0), math.radians(turn_deg)
    straight, turned = (
        approach_unit(SHOULDER_B, obj, dip),
        approach_unit(SHOULDER_B, obj, dip, turn),
    )
    assert np.array_equal(approach_unit(SHOULDER_B, obj, dip, 0.0), straight)
    assert np.linalg.norm(turned) == pytest.approx(1.0) and turned[2] == straight[2]
    angle = math.atan2(turned[1], turned[0]) - math.atan2(straight[1], straight[0])
    assert math.remainder(angle - turn, math.tau) == pytest.approx(0.0, abs=1e-12)
    # the dip search checks the turned wrist point
    d = grasp_dip(obj, SHOULDER_B, 0.0, P.wr_to_ee, 0.0, math.radians(45), turn)
    wr = obj - P.wr_to_ee * approach_unit(SHOULDER_B, obj, d, turn)
    assert clear_of_trunk(wr, 0.0) and ARM_FOLD_M <= np.linalg.norm(wr - SHOULDER_B) <= ARM_REACH_M


def test_each_reach_halted_short_of_the_object_turns_the_next_until_a_hold() -> None:
    ctx = MissionContext(P, ArmGeometry(SHOULDER_B, np.arange(3), np.arange(2), np.arange(7)))
    turns = [ctx.reach_turn()]
    for _ in range(3):
        ctx.blocked_reaches += 1
        turns.append(ctx.reach_turn())
    assert np.degrees(turns).tolist() == pytest.approx([0.0, 45.0, -45.0, 0.0])


def test_preparing_over_a_low_object_lifts_the_wrist_over_the_trunk() -> None:
    obj = np.array([SHOULDER_B[0] + 0.7, 0.0, grasp_z_h(0.3)])
    watch = prepare_point(obj, SHOULDER_B, 0.0, P.wr_to_ee, P.camera_standoff, P.min_standoff)
    assert watch[2] > obj[2] + 0.2 and clear_of_trunk(watch, 0.0)


# --- the grasp pose from a fresh, still camera ---------------------------------------------
def seen(t: float, p_w: tuple[float, float, float], ok: bool = True) -> Detection:
    status = DetectionStatus.OK if ok else DetectionStatus.NO_BLOB
    # 0.14 wide in normalised coordinates at 0.5 m: a 35 mm radius
    return Detection(t, status, area_px=900, depth=0.5, width_n=0.14, p_w=np.array(p_w))


def state(t: float, moving: bool) -> RobotState:
    q = np.zeros(14)
    q[6] = 1.0  # unit quaternion (x, y, z, w)
    v = np.zeros(13)
    v[6:13] = 0.3 if moving else 0.0  # arm joint rates [rad/s]
    return RobotState(t, q, v, np.zeros(0), np.zeros(4, bool))


class Port(BlackboardRef):
    def __init__(self, value: object = None) -> None:
        self.value = value

    def get(self, default: object = None) -> object:
        return self.value

    def set(self, value: object) -> None:
        self.value = value


def test_grasp_pose_fuses_only_fresh_detections_taken_while_the_camera_is_still() -> None:
    geometry = ArmGeometry(SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(P, geometry)
    ctx.state = state(0.0, moving=False)
    ctx.tracker.update(seen(-0.5, (9.0, 9.0, 9.0)))  # stale: before the leaf started
    target, pose = np.array([1.0, 0.0, 0.6]), Port()
    leaf = ComputeGraspPose("compute_grasp_pose", target, pose)  # type: ignore[arg-type]
    leaf.setup(mission=ctx, refs=References())
    leaf.initialise()
    script = [  # (t, moving, detection)
        (0.02, True, seen(0.01, (5.0, 5.0, 5.0))),  # the arm moves: dropped
        (0.06, False, seen(0.05, (1.0, 0.0, 0.6))),  # taken before the stillness was sensed
        (0.10, False, seen(0.09, (1.0, 0.0, 0.6), ok=False)),  # not located
        (0.14, False, seen(0.13, (1.02, 0.0, 0.6))),
        (0.18, False, seen(0.17, (1.04, 0.0, 0.6))),
    ]
    for t, moving, det in script:
        ctx.state = state(t, moving)
        ctx.tracker.update(det)
        assert leaf.update() == Status.RUNNING
    ctx.state = state(0.22, False)
    ctx.tracker.update(seen(0.21, (1.06, 0.0, 0.6)))
    assert leaf.update() == Status.SUCCESS
    # the mean of the three, moved further along the line of sight (base at 0) by the measured
    # radius (35 mm) times sqrt(3)/2, the median visible surface's distance from the axis
    np.testing.assert_allclose(pose.value, [1.04 + 0.035 * math.sqrt(3.0) / 2.0, 0.0, 0.6])


@pytest.mark.parametrize(
    ("target_kind", "height", "rejected"),
    [
        ("bottle", 0.15, True),  # a box's height, 0.0764 m wide: not the bottle it was told
        ("bottle", 0.235, False),
        ("box", 0.15, False),
        ("bottle", float("nan"), False),  # an edge hidden: too little to tell, taken
    ],
)
def test_the_grasp_pose_is_not_taken_from_another_kind(
    target_kind: str, height: float, rejected: bool
) -> None:
    """The fused frames measure the object (the mask's width times its depth, the upper edge
    less the lower): nearer another kind's size than the target's by the margin, the grasp is
    refused, the tracker forgets it and ignores that place from then on."""
    from sag_app.mission.perception import REJECT_RADIUS_M
    from sag_app.sim.object_params import KIND_SHAPES

    geometry = ArmGeometry(SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(P, geometry, kinds=KIND_SHAPES, target_kind=target_kind)
    ctx.state = state(0.0, moving=False)
    where, pose = (1.0, 0.0, 0.6), Port()
    leaf = ComputeGraspPose("compute_grasp_pose", np.array(where), pose)  # type: ignore[arg-type]
    leaf.setup(mission=ctx, refs=References())
    leaf.initialise()
    status = Status.RUNNING
    for k in range(1, 6):
        ctx.state = state(0.04 * k, moving=False)
        det = seen(0.04 * k - 0.01, where)
        width_n = 0.0764 / det.depth
        ctx.tracker.update(replace(det, width_n=width_n, z_low_w=0.5, z_top_w=0.5 + height))
        status = leaf.update()
        if status != Status.RUNNING:
            break
    assert status == (Status.FAILURE if rejected else Status.SUCCESS)
    assert (ctx.tracker.p_w is None) == rejected
    assert [(kind, list(p)) for _, kind, p in ctx.tracker.rejected] == (
        [("box", list(where))] if rejected else []
    )
    ctx.tracker.update(seen(1.0, (where[0] + 0.5 * REJECT_RADIUS_M, 0.0, 0.6)))
    assert (ctx.tracker.last_seen_t == 1.0) != rejected  # the same place again: ignored
