"""The safe stop's leaves: the gait guard reads the latched torque monitor; the fold goes to the
Search's home reference and never touches the gripper."""

from __future__ import annotations

import numpy as np
import pytest
from py_trees.common import Status

from sag_app.control.references import GripperReference, References, WristMode
from sag_app.mission.context import ArmGeometry, GaitStop, MissionContext
from sag_app.mission.params import MissionParams
from sag_app.mission.safe_stop import GaitRunning
from sag_app.mission.search import ArmPosture, Posture
from sag_app.robot.state import RobotState

P = MissionParams()


def _state(t: float, opening: float = 0.0425, force: float = 0.0) -> RobotState:
    q = np.zeros(9)
    q[6] = 1.0  # identity base orientation: H = world
    q[7:9] = opening
    return RobotState(t, q, np.zeros(8), np.zeros(0), np.zeros(4, bool), np.full(2, force))


def _ctx(state: RobotState) -> MissionContext:
    geometry = ArmGeometry(np.zeros(3), np.array([0, 1, 2]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(P, geometry)
    ctx.state = state
    return ctx


def test_gait_running_fails_from_the_latch_on_and_says_which_motor() -> None:
    ctx = _ctx(_state(0.0))
    leaf = GaitRunning("gait_running")
    leaf.setup(mission=ctx)
    assert leaf.update() == Status.SUCCESS and leaf.feedback_message == "gait running"
    ctx.gait_stop = GaitStop("FL_KFE", 14.056)
    assert leaf.update() == Status.FAILURE
    assert leaf.feedback_message == "gait stopped: FL_KFE fell short at t = 14.056 s"


@pytest.mark.parametrize(("holding", "weight"), [(False, 0.0), (True, 9.81 * P.payload_kg)])
def test_the_fold_goes_home_keeps_the_gripper_and_carries_what_the_hand_holds(
    holding: bool, weight: float
) -> None:
    """Home's wrist point and look-at camera; the payload fed forward only if the fingers are
    blocked and squeezing at the start; the gripper's reference (closed) stays as it was."""
    state = _state(0.0, 0.02, -40.0) if holding else _state(0.0)
    ctx, refs = _ctx(state), References()
    refs.gripper = closed = GripperReference(opening=0.0)
    ctx.p_wr_h = ctx.circle.point(0.0)
    leaf = ArmPosture("fold_arm", Posture.FOLD)
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    statuses = []
    for k in range(50):
        ctx.state = _state(0.02 * k, state.q[7], state.finger_force[0])
        statuses.append(leaf.update())
    assert refs.arm.wrist_mode is WristMode.LOOK
    np.testing.assert_allclose(refs.arm.p_wr_h, ctx.circle.point(0.0))
    np.testing.assert_allclose(refs.arm.f_ee_h, [0.0, 0.0, weight])
    assert refs.gripper is closed
    assert statuses[-1] == Status.SUCCESS and statuses[0] == Status.RUNNING
    leaf.stop(Status.INVALID)  # pre-empted or done: the gripper is still not touched
    assert refs.gripper is closed
