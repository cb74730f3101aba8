"""The re-acquire after a back-off (sag_app.mission.recover.LookForObject) and the sighting it
returns to (MissionContext.note_sighting): sensed joints and detections only."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from sag_app.control.references import References, WristMode
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.params import MissionParams
from sag_app.mission.recover import RETURN_RATE, LookForObject
from sag_app.robot.state import RobotState
from sag_app.vision.detector import Detection, DetectionStatus

OBJECT_W = np.array([1.0, 0.0, 0.5])


def state(t: float, q_wr: np.ndarray) -> RobotState:
    q = np.zeros(9)
    q[6] = 1.0  # identity base orientation: H = world
    q[[0, 1, 2]] = 0.0
    full = np.zeros(12)
    full[:9] = q
    full[9:12] = q_wr
    return RobotState(t, full, np.zeros(11), np.zeros(0), np.zeros(4, bool))


def context() -> MissionContext:
    geometry = ArmGeometry(np.zeros(3), np.array([9, 10, 11]), np.array([7, 8]), np.arange(6, 13))
    return MissionContext(MissionParams(), geometry)


def seen(t: float, x: float, y: float) -> Detection:
    return Detection(t, DetectionStatus.OK, x=x, y=y, depth=0.6, p_w=OBJECT_W.copy())


def test_a_sighting_is_the_posture_of_a_new_ok_detection_near_the_image_centre() -> None:
    ctx = context()
    ctx.state, ctx.p_wr_h = state(1.0, np.array([0.1, 0.5, 1.5])), np.array([0.5, 0.0, 0.6])
    ctx.tracker.update(seen(0.97, 0.4, 0.0))  # at the image edge: not a sighting
    ctx.note_sighting()
    assert ctx.sighting is None
    ctx.tracker.update(seen(1.0, 0.05, -0.1))
    ctx.note_sighting()
    assert ctx.sighting is not None and ctx.sighting.t == 1.0
    np.testing.assert_array_equal(ctx.sighting.q_wr, [0.1, 0.5, 1.5])
    ctx.state = state(1.2, np.array([2.0, -2.0, 2.0]))  # moved on, nothing new seen
    ctx.tracker.update(Detection(1.1, DetectionStatus.NO_BLOB))
    ctx.note_sighting()
    np.testing.assert_array_equal(ctx.sighting.q_wr, [0.1, 0.5, 1.5])


def test_reacquire_returns_to_the_sighting_at_a_bounded_rate_then_looks() -> None:
    ctx = context()
    sighting_q = np.array([-7.68, -0.24, 1.67])
    ctx.state, ctx.p_wr_h = state(40.0, sighting_q), np.array([0.55, 0.0, 0.6])
    ctx.tracker.update(seen(40.0, 0.0, 0.0))
    ctx.note_sighting()
    # after the reach: J6 at its limit, J5 and J7 wound by turns (sag_behind, measured)
    q = np.array([-12.02, -2.09, 10.45])
    ctx.state, ctx.p_wr_h = state(50.0, q), np.array([0.65, 0.0, 0.5])
    leaf, refs = LookForObject("reacquire", target=OBJECT_W), References()
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    goal = np.array([-7.68 - 2.0 * math.pi, -0.24, 1.67 + 2.0 * math.pi])  # nearest turns
    previous, t = q.copy(), 50.0
    for _ in range(50):
        assert leaf.update() == Status.RUNNING
        assert refs.arm.wrist_mode is WristMode.HOLD
        step = np.abs(refs.arm.q_wr_d - previous)
        assert step.max() <= RETURN_RATE * 0.02 + 1e-9
        previous = refs.arm.q_wr_d.copy()
        t += 0.02
        ctx.state = state(t, previous)  # the joints follow their reference
    assert np.all(np.sign(goal - q) * (previous - q) > 0.0)  # on the way to the goal
    for _ in range(200):
        assert leaf.update() == Status.RUNNING
        if refs.arm.wrist_mode is not WristMode.HOLD:
            break
        previous = refs.arm.q_wr_d.copy()
        t += 0.02
        ctx.state = state(t, previous)
    assert np.max(np.abs(previous - goal)) < 0.1  # back there (within RETURN_TOL_RAD) ...
    assert t - 50.0 < 2.5 / RETURN_RATE + 0.1  # ... at the rate bound (J7 turns 2.5 rad)
    assert refs.arm.wrist_mode is WristMode.LOOK  # then: look at the estimate
    np.testing.assert_allclose(refs.arm.look_w, OBJECT_W)
    ctx.tracker.update(seen(t, 0.42, 0.2))  # seen at the image edge: keep looking
    assert leaf.update() == Status.RUNNING
    ctx.tracker.update(seen(t + 0.033, 0.1, 0.05))
    assert leaf.update() == Status.SUCCESS


def test_reacquire_with_the_return_switched_off_only_looks() -> None:
    ctx = context()
    ctx.state, ctx.p_wr_h = state(40.0, np.zeros(3)), np.array([0.55, 0.0, 0.6])
    ctx.tracker.update(seen(40.0, 0.0, 0.0))
    ctx.note_sighting()
    ctx.state = state(41.0, np.array([1.0, -2.0, 1.0]))
    leaf, refs = LookForObject("reacquire", OBJECT_W, return_to_sighting=False), References()
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    assert leaf.update() == Status.RUNNING
    assert refs.arm.wrist_mode is WristMode.LOOK


def test_reacquire_without_a_sighting_looks_from_where_it_is() -> None:
    ctx = context()
    ctx.state, ctx.p_wr_h = state(5.0, np.zeros(3)), np.array([0.6, 0.0, 0.7])
    leaf, refs = LookForObject("reacquire", target=OBJECT_W), References()
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    assert leaf.update() == Status.RUNNING
    assert refs.arm.wrist_mode is WristMode.LOOK


def test_the_return_keeps_the_backed_off_height_where_the_sighting_was_lower() -> None:
    ctx = context()
    ctx.state, ctx.p_wr_h = state(20.0, np.zeros(3)), np.array([0.65, -0.15, 0.70])
    ctx.tracker.update(seen(20.0, 0.0, 0.0))
    ctx.note_sighting()  # at the prepared point, over the support
    backed_off = np.array([0.62, -0.16, 0.86])  # back and 5 cm over the reach's end
    ctx.state, ctx.p_wr_h = state(25.0, np.zeros(3)), backed_off.copy()
    leaf, refs = LookForObject("reacquire", target=OBJECT_W), References()
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    t = 25.0
    for _ in range(150):  # the wrist point follows its reference
        leaf.update()
        assert refs.arm.p_wr_h[2] >= backed_off[2] - 1e-9
        t += 0.02
        ctx.state, ctx.p_wr_h = state(t, np.zeros(3)), refs.arm.p_wr_h.copy()
    np.testing.assert_allclose(refs.arm.p_wr_h, [0.65, -0.15, 0.86], atol=1e-6)
    ctx.p_wr_h = np.array([0.62, -0.16, 0.55])  # below the sighting: back up to it
    leaf.initialise()
    for _ in range(150):
        leaf.update()
        t += 0.02
        ctx.state, ctx.p_wr_h = state(t, np.zeros(3)), refs.arm.p_wr_h.copy()
    np.testing.assert_allclose(refs.arm.p_wr_h, [0.65, -0.15, 0.70], atol=1e-6)
