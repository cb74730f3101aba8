"""Swing trajectories and footholds, and the leg torque law (eq. 5, also its stand-in)."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.control.inputs import ControlInput
from sag_app.control.legs import LegController
from sag_app.control.locomotion_params import LegParams, SwingParams
from sag_app.control.references import BaseReference
from sag_app.control.swing import SwingPlanner
from sag_app.control.whole_body import LegPostureHold
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import SCENE_XML, load_robot
from sag_app.robot.state import RobotState

NOMINAL = np.array(
    [[0.41, 0.264, -0.46], [0.41, -0.264, -0.46], [-0.39, 0.264, -0.46], [-0.39, -0.264, -0.46]]
)
T_SW, T_ST = 0.3, 0.46
P_BASE = np.array([1.0, -2.0, 0.5])
ALL = np.ones(4, dtype=bool)
Z3 = np.zeros(3)


def _planner(**kw: object) -> SwingPlanner:
    sp = SwingPlanner(dataclasses.replace(SwingParams(), **kw), NOMINAL)
    sp.lift_off(ALL, P_BASE + np.c_[NOMINAL[:, :2], np.full(4, -0.468)])
    return sp


def _plan(sp: SwingPlanner, s: float, v: np.ndarray = Z3, v_ref: np.ndarray = Z3) -> None:
    sp.plan(np.full(4, s), ALL, P_BASE, 0.0, v, v_ref, 0.0, T_SW, T_ST)


def test_trajectory_endpoints_and_apex() -> None:
    sp = _planner(step_height=0.1, touchdown_depth=0.0, replan_until=0.0)
    sp.p_target[:] = sp.p_start + [0.1, 0.05, 0.0]
    _plan(sp, 0.0)
    np.testing.assert_allclose(sp.p_des, sp.p_start, atol=1e-12)
    np.testing.assert_allclose(sp.v_des, 0.0, atol=1e-12)
    _plan(sp, 1.0)
    np.testing.assert_allclose(sp.p_des, sp.p_target, atol=1e-12)
    np.testing.assert_allclose(sp.v_des, 0.0, atol=1e-12)
    _plan(sp, 0.5)
    np.testing.assert_allclose(sp.p_des[:, 2], sp.p_start[:, 2] + 0.1, atol=1e-12)


def test_velocity_is_time_derivative_of_position() -> None:
    sp = _planner(step_height=0.12, replan_until=0.0)
    sp.p_target[:] = sp.p_start + [[0.1, 0.02, -0.01]] * 4
    h = 1e-6
    for s in np.linspace(0.05, 0.95, 10):
        _plan(sp, s + h / T_SW)
        p_plus = sp.p_des.copy()
        _plan(sp, s - h / T_SW)
        p_minus = sp.p_des.copy()
        _plan(sp, s)
        np.testing.assert_allclose((p_plus - p_minus) / (2 * h), sp.v_des, atol=1e-5)


def test_foothold_under_hip_at_rest_and_raibert_when_walking() -> None:
    sp = _planner(k_raibert=0.0, k_capture=0.0)
    _plan(sp, 0.0)
    np.testing.assert_allclose(sp.p_target[:, :2], P_BASE[:2] + NOMINAL[:, :2], atol=1e-12)
    v = np.array([0.3, 0.0, 0.0])
    _plan(sp, 0.0, v, v)
    # hip at touchdown (0.3 m/s over the whole swing) plus v T_st / 2
    expected_dx = 0.3 * T_SW + 0.3 * T_ST / 2
    np.testing.assert_allclose(sp.p_target[:, 0] - P_BASE[0] - NOMINAL[:, 0], expected_dx)


def test_velocity_error_moves_the_foothold_and_is_clipped() -> None:
    sp = _planner(k_raibert=0.1, k_capture=0.0, max_step=10.0)
    _plan(sp, 0.0, np.array([0.0, 0.5, 0.0]), Z3)  # pushed to the left at 0.5 m/s
    dy = sp.p_target[:, 1] - P_BASE[1] - NOMINAL[:, 1]
    np.testing.assert_allclose(dy, 0.5 * T_ST / 2 + 0.1 * 0.5)
    sp = _planner(max_step=0.05)
    _plan(sp, 0.0, np.array([0.0, 2.0, 0.0]), Z3)
    dy = sp.p_target[:, 1] - P_BASE[1] - NOMINAL[:, 1]
    np.testing.assert_allclose(dy, 0.05)


def test_foothold_frozen_late_in_swing() -> None:
    sp = _planner(replan_until=0.8)
    _plan(sp, 0.5)
    frozen = sp.p_target.copy()
    _plan(sp, 0.9, np.array([1.0, 1.0, 0.0]), Z3)
    np.testing.assert_array_equal(sp.p_target, frozen)


def test_yaw_rate_rotates_the_hip_footprint() -> None:
    sp = _planner(k_raibert=0.0, k_capture=0.0)
    sp.plan(np.zeros(4), ALL, P_BASE, 0.0, Z3, Z3, 1.0, T_SW, T_ST)
    ang = 1.0 * T_SW
    rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    np.testing.assert_allclose(sp.p_target[:, :2], P_BASE[:2] + NOMINAL[:, :2] @ rot.T)


def _jacobians(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(scale=0.3, size=(4, 3, 3))


def test_stance_torque_is_minus_jt_f_plus_h() -> None:
    legs = LegController(LegParams(tau_max=(1e4, 1e4, 1e4)))
    j = _jacobians(1)
    f = np.random.default_rng(2).normal(scale=100.0, size=(4, 3))
    h = np.random.default_rng(3).normal(size=(4, 3))
    z = np.zeros((4, 3))
    out = np.zeros((4, 3))
    legs.compute(j, f, ALL, z, z, h, z, out)
    for i in range(4):
        np.testing.assert_allclose(out[i], -j[i].T @ f[i] + h[i], atol=1e-9)
    # virtual power: tau . qd = -F . (J qd) for every leg (gravity off)
    legs = LegController(LegParams(tau_max=(1e4, 1e4, 1e4), gravity_comp=False))
    legs.compute(j, f, ALL, z, z, h, z, out)
    qd = np.random.default_rng(4).normal(size=(4, 3))
    power_joint = np.einsum("li,li->l", out, qd)
    power_foot = -np.einsum("li,li->l", f, np.einsum("lij,lj->li", j, qd))
    np.testing.assert_allclose(power_joint, power_foot, atol=1e-9)


def test_swing_torque_is_cartesian_pd_through_jt() -> None:
    p = LegParams(kp_swing=(1000.0, 2000.0, 3000.0), kd_swing=(10.0, 20.0, 30.0))
    legs = LegController(dataclasses.replace(p, tau_max=(1e4, 1e4, 1e4), gravity_comp=False))
    j = _jacobians(5)
    e = np.full((4, 3), 0.01)
    ed = np.full((4, 3), 0.1)
    out = np.zeros((4, 3))
    z = np.zeros((4, 3))
    legs.compute(j, np.ones((4, 3)) * 500.0, ~ALL, e, ed, z, z, out)
    f_pd = np.array([1000 * 0.01 + 10 * 0.1, 2000 * 0.01 + 20 * 0.1, 3000 * 0.01 + 30 * 0.1])
    for i in range(4):
        np.testing.assert_allclose(out[i], j[i].T @ f_pd, atol=1e-9)  # the QP force is ignored


def test_torques_are_clipped_to_limits() -> None:
    legs = LegController(LegParams())
    j = np.tile(np.eye(3), (4, 1, 1))
    f = np.full((4, 3), 1000.0)
    out = np.zeros((4, 3))
    z = np.zeros((4, 3))
    legs.compute(j, f, ALL, z, z, z, z, out)
    np.testing.assert_allclose(out, np.tile([-150.0, -208.0, -249.0], (4, 1)))
    assert legs.saturated.all()


@pytest.mark.parametrize("kd", [0.0, 5.0])
def test_stance_damping(kd: float) -> None:
    legs = LegController(dataclasses.replace(LegParams(), kd_stance=kd, gravity_comp=False))
    z = np.zeros((4, 3))
    qd = np.ones((4, 3))
    out = np.zeros((4, 3))
    legs.compute(np.tile(np.eye(3), (4, 1, 1)), z, ALL, z, z, z, qd, out)
    np.testing.assert_allclose(out, -kd)


def test_leg_posture_hold_is_eq5_stance_per_leg() -> None:
    """The vectorised stand-in equals, leg by leg, PD - J_lᵀ (0, 0, m g / 4), clipped."""
    robot = load_robot(mujoco.MjModel.from_xml_path(str(SCENE_XML)))
    ix, rng = robot.index, np.random.default_rng(2)
    q = robot.q_home.copy()
    q[ix.leg_q.ravel()] += rng.uniform(-0.05, 0.05, 12)
    v = rng.normal(scale=0.5, size=robot.pin.nv)
    dyn, hf = RobotDynamics(robot), HorizontalFrame(robot.pin.nv)
    dyn.update(q, v)
    hf.update(dyn)
    state = RobotState(0.0, q, v, np.zeros(21), np.ones(4, dtype=bool))
    hold = LegPostureHold(robot, kp=600.0, kd=30.0)
    tau = hold.compute(ControlInput(state, dyn, hf), BaseReference()).copy()
    f_z = robot.mass * float(np.linalg.norm(robot.pin.gravity.linear)) / 4.0
    limit = np.abs(robot.mj.actuator_ctrlrange[ix.leg_act.ravel()]).max(axis=1).reshape(4, 3)
    for leg, frame in enumerate(ix.frame_feet):
        cols = ix.leg_v[leg]
        pd = 600.0 * (robot.q_home[ix.leg_q[leg]] - q[ix.leg_q[leg]]) - 30.0 * v[cols]
        want = pd - dyn.jacobian(int(frame))[:3, cols].T @ np.array([0.0, 0.0, f_z])
        np.testing.assert_allclose(tau[leg], np.clip(want, -limit[leg], limit[leg]), atol=1e-9)
    assert np.abs(tau).max() > 10.0  # the weight term is there


def test_only_swinging_legs_are_planned() -> None:
    """A leg in stance keeps its foothold and reads its lift-off point at zero velocity."""
    sp = _planner(step_height=0.1)
    swinging = np.array([True, False, False, True])
    sp.p_target[:] = -7.0  # a marker the stance legs must keep
    sp.plan(np.full(4, 0.5), swinging, P_BASE, 0.3, Z3, Z3, 0.0, T_SW, T_ST)
    np.testing.assert_array_equal(sp.p_target[1:3], -7.0)
    assert np.all(sp.p_target[[0, 3]] != -7.0)
    np.testing.assert_array_equal(sp.p_des[1:3], sp.p_start[1:3])
    np.testing.assert_array_equal(sp.v_des[1:3], 0.0)
    # the swinging legs: at mid-swing, half-way in x, y and at the apex in z
    mid = sp.p_start[[0, 3]] + 0.5 * (sp.p_target[[0, 3]] - sp.p_start[[0, 3]])
    np.testing.assert_allclose(sp.p_des[[0, 3], :2], mid[:, :2], atol=1e-12)
    np.testing.assert_allclose(sp.p_des[[0, 3], 2], mid[:, 2] + 0.1, atol=1e-12)
