"""The controller's larger compiled passes against the Python they replaced, to 1e-12 relative.

Each kernel here took over several numpy calls (matrix products included), so its sums run in
index order rather than in numpy's (BLAS) order: the results agree to rounding, not bit for bit.
Every test runs the kernel and the Python reference written here on the same inputs (random,
or the robot at random configurations) and compares them relative to the reference's largest
entry.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sag_app.control.arm_params import ShelbowParams
from sag_app.control.force_qp import ForceQP
from sag_app.control.horizontal_frame import (
    HorizontalFrame,
    _linear_rows_kernel,
    _update_kernel,
)
from sag_app.control.ibvs import stacked_interaction_matrix, wrist_joint_rates_from_features
from sag_app.control.inputs import ControlInput
from sag_app.control.legs import LegController, _eq5_kernel, _finish_kernel, _foot_forces_kernel
from sag_app.control.locomotion import _closed_form_kernel
from sag_app.control.locomotion_params import ForceQPParams, LegParams, SwingParams, TrunkParams
from sag_app.control.look_at import look_features
from sag_app.control.references import ArmReference, BaseReference, GaitMode
from sag_app.control.shelbow import ShelbowController, _eq6_kernel
from sag_app.control.swing import SwingPlanner
from sag_app.control.trunk import TrunkController, _trunk_kernel, _wrench_kernel
from sag_app.control.visual_servo import (
    _compensation_kernel,
    _least_squares3_kernel,
    _look_kernel,
)
from sag_app.control.wrist import _eq8_at_kernel, _eq8_kernel
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.frames import wrap_angle
from sag_app.robot.model import RobotModel, load_robot
from sag_app.robot.state import RobotState
from sag_app.vision.camera_model import R_MJCAM_OPT

RTOL = 1e-12
N_CASES = 50
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def assert_close(got: Any, want: Any) -> None:
    """``got`` equals ``want`` to RTOL relative to ``want``'s largest entry (or to RTOL)."""
    got_a, want_a = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got_a.shape == want_a.shape
    scale = max(1.0, float(np.max(np.abs(want_a)))) if want_a.size else 1.0
    err = float(np.max(np.abs(got_a - want_a))) if want_a.size else 0.0
    assert err <= RTOL * scale, (err, scale, got_a, want_a)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return load_robot()


def _random_state(robot: RobotModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A tilted, yawed base, joints off home, a random velocity."""
    q = robot.q_home.copy()
    rpy = rng.uniform([-0.4, -0.4, -np.pi], [0.4, 0.4, np.pi])
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(rpy)).coeffs()
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    q[7:] += rng.uniform(-0.3, 0.3, robot.pin.nq - 7)
    return q, rng.normal(size=robot.pin.nv)


def _frames(robot: RobotModel) -> list[int]:
    ix = robot.index
    return [*(int(f) for f in ix.frame_feet), ix.frame_wr, ix.frame_ee, ix.frame_camera]


# --- dynamics --------------------------------------------------------------------------------
def test_update_matches_pinocchio_local_crba_and_joint_jacobians(robot: RobotModel) -> None:
    """crba in the WORLD convention gives the M and data.J of crba + computeJointJacobians."""
    rng = np.random.default_rng(1)
    dyn = RobotDynamics(robot)
    data = robot.pin.createData()
    for _ in range(N_CASES):
        q, v = _random_state(robot, rng)
        dyn.update(q, v)
        pin.crba(robot.pin, data, q)
        pin.nonLinearEffects(robot.pin, data, q, v)
        pin.computeJointJacobians(robot.pin, data, q)
        pin.updateFramePlacements(robot.pin, data)
        assert_close(dyn.M, data.M)
        assert_close(dyn.h, data.nle)
        assert_close(dyn.data.J, data.J)
        for f in _frames(robot):
            assert_close(dyn.frame_position(f), data.oMf[f].translation)


def test_frame_jacobians_match_pinocchio(robot: RobotModel) -> None:
    rng = np.random.default_rng(2)
    dyn = RobotDynamics(robot)
    frames = _frames(robot)
    feet = tuple(frames[:4])
    nv = robot.pin.nv
    p_feet, j_feet, v_feet = np.zeros((4, 3)), np.zeros((12, nv)), np.zeros(12)
    j_lin = np.zeros((12, nv))
    for _ in range(N_CASES):
        q, v = _random_state(robot, rng)
        dyn.update(q, v)
        want = {f: pin.getFrameJacobian(robot.pin, dyn.data, f, _LWA) for f in frames}
        for f in frames:
            assert_close(dyn.jacobian(f), want[f])
        dyn.linear_kinematics(feet, v, p_feet, j_feet, v_feet)
        dyn.linear_jacobians(feet, j_lin)
        stacked = np.concatenate([want[f][0:3] for f in feet])
        assert_close(j_feet, stacked)
        assert_close(j_lin, stacked)
        assert_close(v_feet, stacked @ v)
        assert_close(p_feet, [dyn.data.oMf[f].translation for f in feet])


# --- legs (eq. 5) ----------------------------------------------------------------------------
def _eq5_reference(*args: Any) -> None:
    """The foot forces, ``tau = J_lᵀ f`` by numpy's matmul, then the finish (the old path)."""
    (j_legs, f_ground, stance, p_err, v_err, kp, kd, h_legs, qd_legs, gravity_comp, kd_stance,
     tau_max, f, unclipped, tau) = args  # fmt: skip
    _foot_forces_kernel(f_ground, stance, p_err, v_err, kp, kd, f)
    np.matmul(f[:, None, :], j_legs, out=tau[:, None, :])
    _finish_kernel(tau, stance, h_legs, qd_legs, gravity_comp, kd_stance, tau_max, unclipped)


def test_eq5_kernel_matches_the_numpy_path() -> None:
    rng = np.random.default_rng(3)
    for _ in range(N_CASES):
        args = (
            rng.standard_normal((4, 3, 3)), rng.standard_normal((4, 3)) * 300.0,
            rng.uniform(size=4) < 0.6, rng.standard_normal((4, 3)) * 0.05,
            rng.standard_normal((4, 3)), rng.uniform(100, 3000, 3), rng.uniform(10, 100, 3),
            rng.standard_normal((4, 3)) * 10.0, rng.standard_normal((4, 3)),
            bool(rng.uniform() < 0.7), float(rng.uniform(0, 5)), rng.uniform(50, 300, 3),
            np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)),
        )  # fmt: skip
        mine = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        ref = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        _eq5_kernel(*mine)
        _eq5_reference(*ref)
        for k in (12, 13, 14):
            assert_close(mine[k], ref[k])


# --- trunk -----------------------------------------------------------------------------------
def _rotation(rng: np.random.Generator) -> np.ndarray:
    return np.asfortranarray(pin.rpy.rpyToMatrix(rng.uniform(-math.pi, math.pi, 3)))


def test_trunk_kernel_matches_filter_matmul_and_wrench() -> None:
    """The feed-forward's low-pass and ``M_bj (mask ⊙ q̈)`` folded into the wrench kernel."""
    rng = np.random.default_rng(4)
    n = 21
    for ff_mode in (0, 1, 2):
        for _ in range(N_CASES):
            yaw = float(rng.uniform(-4, 4))
            M = np.asfortranarray(rng.standard_normal((n + 6, n + 6)) * 10.0)
            v, h = rng.standard_normal(n + 6), rng.standard_normal(n + 6) * 100.0
            common = (_rotation(rng), v, rng.standard_normal(3), rng.standard_normal(12),
                      float(rng.uniform(-4, 4)), float(rng.uniform(-0.3, 0.3)), math.cos(yaw),
                      math.sin(yaw), rng.uniform(1.0, 5000.0, (4, 3)))  # fmt: skip
            alpha = float(rng.uniform(0.01, 1.0))
            scale, keep, weight = alpha / 1e-3, 1.0 - alpha, float(rng.uniform(500, 2000))
            state = [rng.standard_normal(n), rng.standard_normal(n) * 10.0,
                     (rng.uniform(size=n) < 0.5).astype(float), np.zeros(n), np.zeros(6),
                     np.zeros(12), np.zeros(6)]  # fmt: skip
            mine = [a.copy() for a in state]
            _trunk_kernel(*common, M, h, ff_mode, scale, keep, weight, *mine)
            v_prev, qdd, mask, qdd_m, ff, meas, wrench = (a.copy() for a in state)
            if ff_mode == 2:  # the old path: the filter, then numpy's matmul
                qdd[:] = qdd * keep + (v[6:] - v_prev) * scale
                qdd_m[:] = qdd * mask
                np.matmul(M[0:6, 6:], qdd_m, out=ff)
            if ff_mode >= 1:
                v_prev[:] = v[6:]
            _wrench_kernel(*common, ff, h, ff_mode, weight, meas, wrench)
            for got, want in zip(mine, (v_prev, qdd, mask, qdd_m, ff, meas, wrench), strict=True):
                assert_close(got, want)


def _update_reference_reference(
    trunk: TrunkController, ref: BaseReference, p_base: np.ndarray, yaw: float, dt: float
) -> None:
    """The reference shaping as it was written on Python floats."""

    def step_towards(value: float, target: float, max_step: float) -> float:
        return value + min(max_step, max(-max_step, target - value))

    p = trunk.params
    px, py, pz = p_base.tolist()
    if not trunk._initialised:
        trunk.reset(p_base, yaw, pz, 0.0)
    trot = ref.gait is GaitMode.TROT
    dv = p.max_accel * dt
    vx0, vy0 = trunk.v_ref_h.tolist()
    vx = step_towards(vx0, ref.v_forward if trot else 0.0, dv)
    vy = step_towards(vy0, ref.v_lateral if trot else 0.0, dv)
    if not trot:
        target = 0.0
    elif ref.heading is not None:
        cap = p.max_yaw_rate * ref.turn_scale
        target = min(cap, max(-cap, p.heading_gain * wrap_angle(ref.heading - trunk.yaw_ref)))
    else:
        target = ref.yaw_rate * ref.turn_scale
    trunk.yaw_rate_ref = step_towards(trunk.yaw_rate_ref, target, p.max_yaw_accel * dt)
    c, s = math.cos(yaw), math.sin(yaw)
    vwx, vwy = c * vx - s * vy, s * vx + c * vy
    rx, ry, rz = trunk.p_ref.tolist()
    dx, dy = rx + vwx * dt - px, ry + vwy * dt - py
    n = math.hypot(dx, dy)
    if n > p.max_pos_err:
        dx, dy = dx * p.max_pos_err / n, dy * p.max_pos_err / n
    z = step_towards(rz, ref.height, p.max_height_rate * dt)
    yaw_ref = trunk.yaw_ref + trunk.yaw_rate_ref * dt
    trunk.yaw_ref = yaw + min(p.max_yaw_err, max(-p.max_yaw_err, yaw_ref - yaw))
    trunk.pitch_ref = step_towards(trunk.pitch_ref, ref.pitch, p.max_pitch_rate * dt)
    trunk._ref_flat[0:3] = (px + dx, py + dy, z)
    trunk._ref_flat[6:9] = (vwx, vwy, 0.0)
    trunk.v_ref_h[:] = (vx, vy)
    trunk.w_ref_w[2] = trunk.yaw_rate_ref


def _trunk_state(t: TrunkController) -> list[Any]:
    return [t._buf.copy(), t.yaw_ref, t.yaw_rate_ref, t.pitch_ref]


def _base_reference(rng: np.random.Generator) -> BaseReference:
    return BaseReference(
        gait=GaitMode.TROT if rng.uniform() < 0.7 else GaitMode.STAND,
        v_forward=float(rng.uniform(-0.5, 0.5)), v_lateral=float(rng.uniform(-0.3, 0.3)),
        yaw_rate=float(rng.uniform(-0.5, 0.5)),
        heading=float(rng.uniform(-4, 4)) if rng.uniform() < 0.5 else None,
        height=float(rng.uniform(0.4, 0.6)), pitch=float(rng.uniform(-0.2, 0.2)),
    )  # fmt: skip


def test_reference_kernel_matches_the_python_floats() -> None:
    rng = np.random.default_rng(5)
    mine, ref = TrunkController(TrunkParams(), 140.0, 21), TrunkController(TrunkParams(), 140.0, 21)
    p_base = np.array([0.1, -0.2, 0.5])
    for k in range(400):  # one trajectory of references, from the first (initialising) call
        base = _base_reference(rng)
        p_base = p_base + rng.standard_normal(3) * 0.01
        yaw, dt = float(rng.uniform(-4, 4)), 1e-3 if k % 7 else 0.0
        mine.update_reference(base, p_base, yaw, dt)
        _update_reference_reference(ref, base, p_base, yaw, dt)
        for got, want in zip(_trunk_state(mine), _trunk_state(ref), strict=True):
            assert_close(got, want)


def test_trunk_step_is_update_reference_then_compute_wrench(robot: RobotModel) -> None:
    rng = np.random.default_rng(6)
    n = robot.pin.nv - 6
    mine = TrunkController(TrunkParams(), robot.mass, n)
    ref = TrunkController(TrunkParams(), robot.mass, n)
    dyn, hf = RobotDynamics(robot), HorizontalFrame(robot.pin.nv)
    for k in range(N_CASES):
        q, v = _random_state(robot, rng)
        dyn.update(q, v)
        hf.update(dyn)
        state = RobotState(t=1e-3 * k, q=q, v=v, tau=np.zeros(21), foot_contact=np.ones(4, bool))
        inp, base, dt = ControlInput(state, dyn, hf), _base_reference(rng), 1e-3
        got = mine.step(base, inp, dt).copy()
        ref.update_reference(base, hf.p_wb, hf.yaw, dt)
        assert_close(got, ref.compute_wrench(inp, dt))
        for a, b in zip(_trunk_state(mine), _trunk_state(ref), strict=True):
            assert_close(a, b)


# --- the Horizontal Frame ---------------------------------------------------------------------
def test_horizontal_frame_kernels_match_the_numpy_path(robot: RobotModel) -> None:
    rng = np.random.default_rng(7)
    dyn, nv = RobotDynamics(robot), robot.pin.nv
    for _ in range(N_CASES):
        q, v = _random_state(robot, rng)
        dyn.update(q, v)
        R_wb = dyn.base_rotation
        R_wh, row_w, yaw_row, corr = (
            np.zeros(9),
            np.array([0.0, 0.0, 1.0]),
            np.zeros(nv),
            np.zeros(3),
        )
        yaw, c, s = _update_kernel(R_wb, R_wh, row_w, yaw_row, corr)
        a0, a1, a2 = R_wb[:, 0].tolist()
        n2 = a0 * a0 + a1 * a1
        want_yaw = math.atan2(a1, a0)
        want_row = np.array([-a2 * a0 / n2, -a2 * a1 / n2, 1.0])
        want_yaw_row = want_row @ R_wb
        assert (yaw, c, s) == (want_yaw, math.cos(want_yaw), math.sin(want_yaw))
        assert_close(R_wh, [c, -s, 0, s, c, 0, 0, 0, 1])
        assert_close(row_w, want_row)
        assert_close(yaw_row[3:6], want_yaw_row)
        assert_close(corr, -want_yaw_row)
        hf = HorizontalFrame(nv)
        hf.update(dyn)
        for frame in (robot.index.frame_wr, robot.index.frame_ee, robot.index.frame_camera):
            J_w, p_f = dyn.jacobian(frame), dyn.frame_position(frame)
            want_work = np.zeros((6, nv))
            _linear_rows_kernel(J_w, R_wb, p_f, dyn.base_position, hf.yaw_row, want_work)
            assert_close(hf.linear_jacobian(frame), hf.R_wh.T @ want_work[:3])


# --- Shelbow (eq. 6) ---------------------------------------------------------------------------
@pytest.mark.parametrize("moving", [False, True])
def test_shelbow_kernel_matches_the_numpy_path(robot: RobotModel, moving: bool) -> None:
    rng = np.random.default_rng(8)
    dyn, hf = RobotDynamics(robot), HorizontalFrame(robot.pin.nv)
    sh = ShelbowController(robot, ShelbowParams())
    ix = robot.index
    for k in range(N_CASES):
        q, v = _random_state(robot, rng)
        dyn.update(q, v)
        hf.update(dyn)
        state = RobotState(t=1e-3 * k, q=q, v=v, tau=np.zeros(21), foot_contact=np.ones(4, bool))
        ref = ArmReference(p_wr_h=rng.standard_normal(3), v_wr_h=rng.standard_normal(3))
        posture, rate = rng.standard_normal(4), rng.standard_normal(4)
        out = np.zeros(4)
        if moving:
            sh.compute(ControlInput(state, dyn, hf), ref, out, posture, rate)
        else:
            sh.compute(ControlInput(state, dyn, hf), ref, out)
        # the old path: position_into, numpy's J_h v, then eq. 6 on the gathered views
        J_h = hf.linear_jacobian(sh.frame)
        x, xd, force, want = np.zeros(3), J_h @ v, np.zeros(3), np.zeros(4)
        hf.position_into(sh.frame, x)
        p = sh.params
        sv, sq = list(ix.shelbow_v), list(ix.shelbow_q)
        _eq6_kernel(
            sh._kp, sh._kd, ref.p_wr_h, ref.v_wr_h, x, xd, J_h[:, sv], dyn.h[sv], q[sq], v[sv],
            posture if moving else sh._q0, rate if moving else np.zeros(4),
            p.kp_null_reach if moving else p.kp_null,
            p.kd_null_reach if moving else sh.posture_damping(q),
            moving, force, want,
        )  # fmt: skip
        assert_close(out, want)
        assert_close(sh.x_h, x)
        assert_close(sh.xd_h, xd)
        assert_close(sh.force_h, force)


# --- the servo's compensation -----------------------------------------------------------------
def test_compensation_kernel_matches_the_numpy_path(robot: RobotModel) -> None:
    rng = np.random.default_rng(9)
    dyn = RobotDynamics(robot)
    cam, servo = robot.index.frame_camera, np.asarray(robot.index.wrist_v, dtype=np.intp)
    signs = np.diag(R_MJCAM_OPT).copy()  # the optical frame: a column sign flip
    for _ in range(N_CASES):
        q, v = _random_state(robot, rng)
        dyn.update(q, v)
        J, R_wf, R_wb = dyn.jacobian(cam), dyn.frame_rotation(cam), dyn.base_rotation
        x, y, depth = (*rng.uniform(-0.4, 0.4, 2), float(rng.uniform(0.3, 3.0)))
        L = stacked_interaction_matrix(x, y, depth, R_wb.T @ (R_wf * signs))
        R_wc, M, A, w6, e_dot, out = (np.zeros(s) for s in ((3, 3), (3, 6), (3, 3), 6, 3, 3))
        _compensation_kernel(J, R_wf, signs, L, R_wb, v, servo, R_wc, M, A, w6, e_dot, out)
        # the old path: numpy's products, then the 3 x 3 least squares
        want_R_wc = R_wf * signs
        R_cw = want_R_wc.T
        want_M = np.hstack([L[:, :3] @ R_cw, L[:, 3:] @ R_cw])
        J_s = J[:, servo]
        want_A = want_M @ J_s
        want_e = want_M @ (J @ v - J_s @ v[servo])
        want_e[2] -= L[2, 3:] @ (R_cw @ (R_wb @ v[3:6]))
        want = np.zeros(3)
        _least_squares3_kernel(want_A, want_e, 1e-8, want)
        assert_close(R_wc, want_R_wc)
        assert_close(M, want_M)
        assert_close(A, want_A)
        assert_close(e_dot, want_e)
        assert_close(out, want)


# --- the look-at law --------------------------------------------------------------------------
def test_look_kernel_matches_look_features_and_the_feature_jacobian_law(robot: RobotModel) -> None:
    rng = np.random.default_rng(10)
    dyn = RobotDynamics(robot)
    cam, servo = robot.index.frame_camera, np.asarray(robot.index.wrist_v, dtype=np.intp)
    signs = np.diag(R_MJCAM_OPT).copy()  # the optical frame: a column sign flip
    for _ in range(N_CASES):
        q, v = _random_state(robot, rng)
        dyn.update(q, v)
        p_wc, R_wf, R_wb, J = (
            dyn.frame_position(cam), dyn.frame_rotation(cam), dyn.base_rotation, dyn.jacobian(cam)
        )  # fmt: skip
        target = p_wc + rng.uniform(-2.0, 2.0, 3)
        lam = float(rng.uniform(0.5, 5.0))
        e, qdot = np.zeros(3), np.zeros(3)
        _look_kernel(target, p_wc, R_wf, signs, R_wb, J, servo, lam, e, qdot)
        R_wc = R_wf @ np.diag(signs)
        want_e, depth, R_cb = look_features(target, p_wc, R_wc, R_wb)
        L = stacked_interaction_matrix(want_e[0], want_e[1], depth, R_cb)
        want = wrist_joint_rates_from_features(want_e, L, J[:, servo], R_wc, lam)
        assert_close(e, want_e)
        # the pseudo-inverse amplifies the products' last-bit differences by A's condition
        A = L @ np.vstack([R_wc.T @ J[:3, servo], R_wc.T @ J[3:, servo]])
        cond = float(np.linalg.cond(A))
        err = float(np.max(np.abs(qdot - want)))
        assert err <= RTOL * max(1.0, cond) * max(1.0, float(np.max(np.abs(want)))), (err, cond)


# --- the QP's closed form and eq. 5 in one pass -------------------------------------------------
def test_closed_form_kernel_matches_force_qp_and_the_leg_law() -> None:
    rng = np.random.default_rng(11)
    qp, legs = ForceQP(ForceQPParams()), LegController(LegParams())
    nv, leg_v = 27, np.arange(6, 18, dtype=np.intp)
    feasible = 0
    for _ in range(4 * N_CASES):
        feet = np.array(
            [[0.4, 0.3, -0.5], [0.4, -0.3, -0.5], [-0.4, 0.3, -0.5], [-0.4, -0.3, -0.5]]
        )
        p_wb = rng.standard_normal(3)
        p_feet = feet + p_wb + 0.05 * rng.standard_normal((4, 3))
        stance = rng.uniform(size=4) < 0.8
        wrench = np.array([0.0, 0.0, 1400.0, 0.0, 0.0, 0.0]) + rng.standard_normal(6) * 150.0
        j_legs, p_err, v_err = (rng.standard_normal(s) for s in ((4, 3, 3), (4, 3), (4, 3)))
        h, v = rng.standard_normal(nv) * 20.0, rng.standard_normal(nv)
        kp, kd, tau_max = legs.gains
        lp = legs.params
        f_ground, p_rel, tau = np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3))
        ok = _closed_form_kernel(
            p_wb, wrench, h, v, tau, p_feet, stance, qp.regularisation, qp.params.mu,
            qp.params.f_min, qp.params.f_max, qp.forces, f_ground, p_rel, j_legs, p_err, v_err,
            kp, kd, leg_v, lp.gravity_comp, lp.kd_stance, tau_max, legs.f_foot, legs.unclipped,
            np.zeros((2, 4, 3)),
        )  # fmt: skip
        got = (f_ground.copy(), legs.f_foot.copy(), legs.unclipped.copy(), tau.copy())
        want_rel = p_feet - p_wb
        assert_close(p_rel, want_rel)
        before = qp.closed_form
        want_f = qp.solve(wrench, want_rel, stance).copy()
        assert ok == (qp.closed_form > before or not stance.any())
        if not ok:
            continue
        feasible += 1
        want_tau = np.zeros((4, 3))
        legs.compute(j_legs, want_f, stance, p_err, v_err, h[leg_v].reshape(4, 3),
                     v[leg_v].reshape(4, 3), want_tau)  # fmt: skip
        for a, b in zip(got, (want_f, legs.f_foot, legs.unclipped, want_tau), strict=True):
            assert_close(a, b)
    assert feasible > N_CASES  # most cases take the closed form


# --- the state reader's conversion ------------------------------------------------------------
def _mj_to_pin_reference(robot: RobotModel, qpos: np.ndarray, qvel: np.ndarray) -> Any:
    """The conversion as written with MuJoCo's quaternion functions."""
    ix = robot.index
    a, b = ix.root_qpos, ix.root_qvel
    q, v = np.empty(robot.pin.nq), np.empty(robot.pin.nv)
    quat = np.array(qpos[a + 3 : a + 7])
    mujoco.mju_normalize4(quat)
    w, x, y, z = quat.tolist()
    q[0:3], q[3:7], q[7:] = qpos[a : a + 3], (x, y, z, w), qpos[ix.joint_qpos]
    mujoco.mju_rotVecQuat(v[0:3], qvel[b : b + 3], np.array([w, -x, -y, -z]))
    v[3:6], v[6:] = qvel[b + 3 : b + 6], qvel[ix.joint_qvel]
    return q, v


def test_mj_to_pin_matches_mujoco_quaternion_functions(robot: RobotModel) -> None:
    rng = np.random.default_rng(12)
    a, b = robot.index.root_qpos, robot.index.root_qvel
    for k in range(4 * N_CASES):
        qpos = rng.standard_normal(robot.mj.nq)
        qvel = rng.standard_normal(robot.mj.nv)
        if k % 4 == 0:  # a unit quaternion (left alone), and a base at rest
            qpos[a + 3 : a + 7] /= np.linalg.norm(qpos[a + 3 : a + 7])
            qvel[b : b + 3] = 0.0
        q, v = robot.mj_to_pin(qpos, qvel)
        want_q, want_v = _mj_to_pin_reference(robot, qpos, qvel)
        assert_close(q, want_q)
        assert_close(v, want_v)


def test_eq8_at_kernel_is_eq8_on_the_wrist_entries(robot: RobotModel) -> None:
    rng = np.random.default_rng(13)
    q0, v0 = int(robot.index.wrist_q[0]), int(robot.index.wrist_v[0])
    for _ in range(N_CASES):
        q, v, h = rng.standard_normal(28), rng.standard_normal(27), rng.standard_normal(27)
        q_d, qd_d = rng.standard_normal(3), rng.standard_normal(3)
        got, want = np.zeros(3), np.zeros(3)
        _eq8_at_kernel(q_d, qd_d, q, v, h, q0, v0, 100.0, 5.0, got)
        s_q, s_v = slice(q0, q0 + 3), slice(v0, v0 + 3)
        _eq8_kernel(q_d, q[s_q], qd_d, v[s_v], h[s_v], 100.0, 5.0, want)
        assert_close(got, want)


# --- the swing legs --------------------------------------------------------------------------
def test_swing_errors_kernel_matches_plan_and_the_numpy_errors() -> None:
    rng = np.random.default_rng(14)
    nominal = np.array([[0.4, 0.25, -0.5], [0.4, -0.25, -0.5], [-0.4, 0.25, -0.5],
                        [-0.4, -0.25, -0.5]])  # fmt: skip
    mine, ref = SwingPlanner(SwingParams(), nominal), SwingPlanner(SwingParams(), nominal)
    p_err, v_err = np.zeros((4, 3)), np.zeros((4, 3))
    want_p, want_v = np.zeros((4, 3)), np.zeros((4, 3))
    for k in range(8 * N_CASES):
        if k % 40 == 0:
            lift = rng.uniform(size=4) < 0.5
            p0 = rng.standard_normal((4, 3)) * 0.3
            mine.lift_off(lift, p0)
            ref.lift_off(lift, p0)
        stance = rng.uniform(size=4) < 0.5
        phase = np.where(stance, 0.0, rng.uniform(0.0, 1.0, 4))
        args = (rng.standard_normal(3) * 0.5 + [0, 0, 0.5], float(rng.uniform(-4, 4)),
                rng.standard_normal(3) * 0.5, rng.standard_normal(3) * 0.5,
                float(rng.uniform(-0.5, 0.5)), 0.3, 0.45)  # fmt: skip
        p_feet, v_feet = rng.standard_normal((4, 3)), rng.standard_normal((4, 3))
        mine.errors(stance, phase, *args, p_feet, v_feet, p_err, v_err)
        ref.plan(phase, ~stance, *args)
        if not stance.all():
            np.subtract(ref.p_des, p_feet, out=want_p)
            np.subtract(ref.v_des, v_feet, out=want_v)
        for a, b in ((mine.p_target, ref.p_target), (mine._pv, ref._pv), (p_err, want_p),
                     (v_err, want_v)):  # fmt: skip
            assert_close(a, b)
