"""The Approach's wrist point leaves the wrist room to follow a bottle thrown upwards.

A static pose: the wrist point on its circle at the Approach's point for a bottle held at hand
height ahead of the robot, the camera on the line of sight (solved once, as the grasp's reach
is). At that pose, how fast can the wrist alone move the bottle's image upwards, its roll held
(the 3 × 3 feature Jacobian of J5-J7, each joint at most at its rate bound)? Up is where a
thrown bottle goes first, and the image is narrower up and down than across.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sag_app.control import ibvs
from sag_app.control.arm_params import IbvsParams
from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.mission.context import ArmGeometry
from sag_app.mission.geometry import SearchCircle
from sag_app.mission.params import MissionParams
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel, load_robot
from sag_app.vision.camera_model import R_MJCAM_OPT

HAND_H = np.array([3.5, 0.3, 0.55])  # a bottle in a hand 3.5 m ahead, at shoulder height, in H
#: image motions [1/s] (x right, y down; the roll held): up, across, and up and across
DIRECTIONS = ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.7, -0.7, 0.0], [-0.7, -0.7, 0.0])


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return load_robot()


def _shelbow_to(
    robot: RobotModel, dyn: RobotDynamics, hf: HorizontalFrame, q: np.ndarray, wr_h: np.ndarray
) -> None:
    """J1-J4 in ``q`` put WR at ``wr_h``, the rest of the motion towards home (eq. 6's null-space
    posture), by damped least squares."""
    ix = robot.index
    sh_q, sh_v = np.asarray(ix.shelbow_q), np.asarray(ix.shelbow_v)
    for _ in range(200):
        dyn.update(q, np.zeros(robot.pin.nv))
        hf.update(dyn)
        J = hf.linear_jacobian(ix.frame_wr)[:, sh_v]
        J_pinv = J.T @ np.linalg.inv(J @ J.T + 1e-6 * np.eye(3))
        step = J_pinv @ (wr_h - hf.position(ix.frame_wr))
        step += 0.1 * (np.eye(4) - J_pinv @ J) @ (robot.q_home[sh_q] - q[sh_q])
        q[sh_q] += step


def _camera_features(
    robot: RobotModel, dyn: RobotDynamics, hf: HorizontalFrame
) -> tuple[np.ndarray, np.ndarray]:
    """The hand's features ``e`` (3,) and the wrist's feature Jacobian ``A`` (3, 3) (eqs. 9-10
    through the camera Jacobian, as the servo forms them)."""
    ix = robot.index
    R_wc = dyn.frame_rotation(ix.frame_camera) @ R_MJCAM_OPT
    p_c = R_wc.T @ (hf.to_world(HAND_H) - dyn.frame_position(ix.frame_camera))
    R_cb = dyn.base_rotation.T @ R_wc
    x, y = p_c[0] / p_c[2], p_c[1] / p_c[2]
    L = ibvs.stacked_interaction_matrix(x, y, p_c[2], R_cb)
    J = dyn.jacobian(ix.frame_camera)[:, ix.wrist_v]
    A = L[:, :3] @ R_wc.T @ J[:3] + L[:, 3:] @ R_wc.T @ J[3:]
    return np.array([x, y, R_cb[2, 0]]), A


def _rates(robot: RobotModel, offset_deg: float) -> tuple[float, list[float]]:
    """(|J6| [rad], the fastest upward image rate [1/s]) at the Approach's pose for
    ``HAND_H`` with the wrist point ``offset_deg`` right of its bearing."""
    p = MissionParams()
    ix = robot.index
    shoulder = ArmGeometry.of(robot).shoulder_b
    circle = SearchCircle(np.array([shoulder[0], shoulder[1], p.search_height]),
                          p.search_radius, math.radians(p.search_limit_deg))  # fmt: skip
    dyn, hf = RobotDynamics(robot), HorizontalFrame(robot.pin.nv)
    q = robot.q_home.copy()
    _shelbow_to(robot, dyn, hf, q, circle.approach_point(HAND_H, math.radians(offset_deg)))
    wrist_q = np.asarray(ix.wrist_q)
    for _ in range(100):  # the servo's law to convergence: the camera on the hand, level
        dyn.update(q, np.zeros(robot.pin.nv))
        hf.update(dyn)
        e, A = _camera_features(robot, dyn, hf)
        q[wrist_q] -= 0.5 * np.linalg.solve(A, e)
    assert np.abs(e).max() < 1e-6
    bound = IbvsParams().max_rate
    rates = [bound / float(np.abs(np.linalg.solve(A, d)).max()) for d in DIRECTIONS]
    return abs(float(q[wrist_q[1]])), rates


def test_the_offset_at_shoulder_height_lets_the_wrist_move_the_image_at_its_rated_speed(
    robot,
) -> None:
    """Every direction at the rate bound or faster at the offset for an object level with the
    shoulder (70°); not up at the low objects' 40° (the bend across the line of sight leaves
    up to J5, at sin J6 of its rate), not across at the paper's point (J6 near 0: J5 and J7
    nearly coaxial)."""
    bound = IbvsParams().max_rate
    p = MissionParams()
    j6_paper, paper = _rates(robot, 0.0)
    j6_40, at_40 = _rates(robot, p.circle_offset_deg)
    j6, rates = _rates(robot, p.circle_offset_level_deg)
    assert (p.circle_offset_deg, p.circle_offset_level_deg) == (40.0, 70.0)
    assert j6_paper < 0.3 and min(paper) < 0.5 * bound
    assert at_40[0] < 0.85 * bound  # up
    assert j6 > max(j6_40, 1.0) and min(rates) > bound
