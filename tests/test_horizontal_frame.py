"""Horizontal Frame: pose, and its Jacobians against finite differences on the manifold."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel, load_robot


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return load_robot()


def random_state(robot: RobotModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random configuration with a tilted, yawed base and a random velocity."""
    q = robot.q_home.copy()
    rpy = rng.uniform([-0.4, -0.4, -np.pi], [0.4, 0.4, np.pi])
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(rpy)).coeffs()
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    q[7:] += rng.uniform(-0.3, 0.3, robot.pin.nq - 7)
    v = rng.normal(size=robot.pin.nv)
    return q, v


def frame_at(robot: RobotModel, q: np.ndarray) -> tuple[RobotDynamics, HorizontalFrame]:
    dyn = RobotDynamics(robot)
    dyn.update(q, np.zeros(robot.pin.nv))
    hf = HorizontalFrame(robot.pin.nv)
    hf.update(dyn)
    return dyn, hf


def test_frame_is_horizontal_with_x_along_projected_base_x(robot: RobotModel) -> None:
    q, _ = random_state(robot, np.random.default_rng(0))
    dyn, hf = frame_at(robot, q)
    R_wb = dyn.data.oMi[1].rotation
    assert hf.R_wh[:, 2] == pytest.approx([0.0, 0.0, 1.0])
    x_proj = np.array([R_wb[0, 0], R_wb[1, 0], 0.0])
    assert hf.R_wh[:, 0] == pytest.approx(x_proj / np.linalg.norm(x_proj))
    assert hf.p_wb == pytest.approx(q[0:3])
    p_w = dyn.frame_position(robot.index.frame_wr)
    assert hf.to_world(hf.position(robot.index.frame_wr)) == pytest.approx(p_w)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_jacobians_match_finite_differences(robot: RobotModel, seed: int) -> None:
    """``ṗ_h = J_h,lin v`` and ``ω_h = J_h,ang v`` for WR and EE, with pin.integrate."""
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    _, hf = frame_at(robot, q)
    eps = 1e-6
    for frame in (robot.index.frame_wr, robot.index.frame_ee):
        J = hf.jacobian(frame).copy()
        _, hf_p = frame_at(robot, pin.integrate(robot.pin, q, eps * v))
        _, hf_m = frame_at(robot, pin.integrate(robot.pin, q, -eps * v))
        fd_lin = (hf_p.position(frame) - hf_m.position(frame)) / (2 * eps)
        R_rel = hf_p.rotation(frame) @ hf_m.rotation(frame).T  # R_hf(t+) R_hf(t-)^T
        fd_ang = pin.log3(R_rel) / (2 * eps)
        assert J[:3] @ v == pytest.approx(fd_lin, abs=1e-6)
        assert J[3:] @ v == pytest.approx(fd_ang, abs=1e-6)


def test_arm_columns_are_the_rotated_world_jacobian(robot: RobotModel) -> None:
    q, _ = random_state(robot, np.random.default_rng(4))
    dyn, hf = frame_at(robot, q)
    arm = np.asarray(robot.index.arm_v)
    J_w = dyn.jacobian(robot.index.frame_wr)
    assert hf.jacobian(robot.index.frame_wr)[:3, arm] == pytest.approx(hf.R_wh.T @ J_w[:3, arm])


def test_yaw_row_matches_finite_differences(robot: RobotModel) -> None:
    """∂ψ/∂v for a base roll about a tilted base x axis (the yaw changes too)."""
    q, _ = random_state(robot, np.random.default_rng(5))
    _, hf = frame_at(robot, q)
    v = np.zeros(robot.pin.nv)
    v[3] = 1.0  # base angular velocity along the base x axis
    yaw_rate = hf.yaw_row @ v
    q2 = pin.integrate(robot.pin, q, 1e-6 * v)
    _, hf2 = frame_at(robot, q2)
    assert (hf2.yaw - hf.yaw) / 1e-6 == pytest.approx(yaw_rate, abs=1e-5)
