"""The base estimator on synthetic trajectories: a known base motion with the four feet fixed on
the ground, truth generated analytically (base) and by the leg kinematics (joints)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from sag_app.robot.model import RobotModel, load_robot
from sag_app.sensing.estimator import BaseEstimator
from sag_app.sensing.imu import ImuModel
from sag_app.sensing.joint_sensors import JointSensors
from sag_app.sensing.leg_kinematics import LegKinematics
from sag_app.sensing.params import EstimatorParams, ImuParams, SensingParams

DT = 1e-3
G_W = np.array([0.0, 0.0, -9.81])
WEIGHT = 136.0 * 9.81  # [N], shared by the four feet


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return load_robot()


def _sines(t: float, terms: tuple[tuple[float, float, float], ...]) -> np.ndarray:
    """Value, first and second derivative of a sum of ``A sin(2π f t + φ)``."""
    out = np.zeros(3)
    for amp, freq, phase in terms:
        w = 2 * math.pi * freq
        s, c = math.sin(w * t + phase), math.cos(w * t + phase)
        out += amp * np.array([s, w * c, -w * w * s])
    return out


@dataclass
class Motion:
    """A smooth forward move of ``distance`` over ``duration`` with sway and attitude swings."""

    distance: float = 0.3
    duration: float = 3.0
    still: bool = False

    def base(self, t: float) -> tuple[np.ndarray, ...]:
        """Position, velocity, acceleration (world), rpy and rpy rates."""
        if self.still:
            zero = np.zeros(3)
            return np.array([0.0, 0.0, 0.5]), zero, zero, zero, zero
        big_t, d = self.duration, self.distance
        w = 2 * math.pi / big_t
        s, c = math.sin(w * t), math.cos(w * t)
        x = np.array([d * (t / big_t - s / (2 * math.pi)), d / big_t * (1 - c), d / big_t * w * s])
        y = _sines(t, ((0.03, 0.5, 0.0),))
        z = _sines(t, ((0.02, 0.8, 0.0),)) + np.array([0.5, 0.0, 0.0])
        roll, pitch = _sines(t, ((0.05, 0.7, 0.0),)), _sines(t, ((0.04, 0.9, 0.3),))
        yaw = _sines(t, ((0.1, 0.3, 0.0),))
        p, v, a = (np.array([x[i], y[i], z[i]]) for i in range(3))
        return p, v, a, np.array([roll[0], pitch[0], yaw[0]]), np.array([roll[1], pitch[1], yaw[1]])


def _rot(rpy: np.ndarray) -> np.ndarray:
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])  # fmt: skip


def _omega_b(rpy: np.ndarray, rate: np.ndarray) -> np.ndarray:
    (r, p, _), (dr, dp, dy) = rpy, rate
    return np.array([dr - dy * math.sin(p), dp * math.cos(r) + dy * math.cos(p) * math.sin(r),
                     -dp * math.sin(r) + dy * math.cos(p) * math.cos(r)])  # fmt: skip


def _quat(rot: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.ravel())
    return quat


def _rpy_of(quat_xyzw: np.ndarray) -> np.ndarray:
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.roll(quat_xyzw, 1))
    r = rot.reshape(3, 3)
    return np.array(
        [math.atan2(r[2, 1], r[2, 2]), -math.asin(r[2, 0]), math.atan2(r[1, 0], r[0, 0])]
    )


def _ik(kin: LegKinematics, q: np.ndarray, target: np.ndarray, g_b: np.ndarray) -> None:
    """Newton steps on the four legs, ``q`` in place, to feet ``target`` (base frame)."""
    for _ in range(4):
        kin.update(q, g_b)
        q += np.linalg.solve(kin.jac, (target - kin.p_feet)[:, :, None])[:, :, 0]
    kin.update(q, g_b)


def run(robot: RobotModel, motion: Motion, params: SensingParams, seed: int = 0) -> dict:
    """Sensors and estimator along ``motion``; returns the truth and estimate histories."""
    rng = np.random.default_rng(seed)
    ix = robot.index
    legs = np.asarray(ix.leg_q) - 7
    imu = ImuModel(params.imu, DT, rng, G_W)
    joints = JointSensors.for_robot(ix, params.joints, params.gripper, DT, rng)
    est = BaseEstimator.for_robot(robot, params.estimator, params.contact, DT)
    est.kin.foot_radius[:] = 0.0  # the synthetic feet are points fixed on the ground: no rolling
    kin = LegKinematics.from_model(robot.mj)
    q_j = np.array(robot.q_home[7:])
    q_legs = q_j[legs].copy()
    p0, _, _, rpy0, _ = motion.base(0.0)
    kin.update(q_legs, _rot(rpy0).T @ G_W)
    feet_w = p0 + kin.p_feet @ _rot(rpy0).T  # fixed on the ground
    floor = np.array([0.0, 0.0, feet_w[:, 2].mean()])  # the flat floor the feet stand on: z = 0
    feet_w -= floor
    p0 = p0 - floor
    q0 = np.concatenate([p0, np.roll(_quat(_rot(rpy0)), -1), q_j])
    est.reset(q0)
    n = round(motion.duration / DT)
    hist = {k: np.zeros((n, 3)) for k in ("p", "v_b", "rpy", "p_est", "v_est", "rpy_est")}
    hist["contact"] = np.zeros((n, 4), dtype=bool)
    tau = np.zeros(len(q_j))
    for k in range(n):
        p, v, a, rpy, rate = motion.base(k * DT)
        p = p - floor
        rot = _rot(rpy)
        omega = _omega_b(rpy, rate)
        g_b = rot.T @ G_W
        if k == 0 or not motion.still:
            _ik(kin, q_legs, (feet_w - p) @ rot, g_b)
        q_j[legs] = q_legs
        f_b = rot.T @ np.array([0.0, 0.0, WEIGHT / 4])
        tau[legs] = kin.tau_g - kin.jac.transpose(0, 2, 1) @ f_b
        imu.sample(_quat(rot), omega, a)
        joints.sample(q_j, tau)
        est.update(imu.out, joints.out)
        hist["p"][k], hist["v_b"][k], hist["rpy"][k] = p, rot.T @ v, rpy
        hist["p_est"][k], hist["v_est"][k] = est.q[0:3], est.v[0:3]
        hist["rpy_est"][k] = _rpy_of(est.q[3:7])
        hist["contact"][k] = est.contact
    hist["gyro_bias"], hist["gyro_bias_true"] = est.gyro_bias.copy(), imu.bias[0:3].copy()
    hist["q_est"], hist["v_est_all"] = est.q.copy(), est.v.copy()
    return hist


def test_tracks_a_swaying_forward_move_within_bounds(robot: RobotModel) -> None:
    motion = Motion()
    h = run(robot, motion, SensingParams())
    v_rms = math.sqrt(np.mean(np.sum((h["v_est"] - h["v_b"]) ** 2, axis=1)))
    rp_rms = np.degrees(np.sqrt(np.mean((h["rpy_est"] - h["rpy"])[:, 0:2] ** 2, axis=0)))
    yaw_drift = math.degrees(abs(h["rpy_est"][-1, 2] - h["rpy"][-1, 2])) / (motion.duration / 60)
    path = np.sum(np.linalg.norm(np.diff(h["p"], axis=0), axis=1))
    drift = np.linalg.norm(h["p_est"][-1] - h["p"][-1]) / path
    print(f"v rms {v_rms:.4f} m/s, roll/pitch rms {rp_rms} deg, yaw {yaw_drift:.4f} deg/min, "
          f"position drift {100 * drift:.3f} % of {path:.3f} m")  # fmt: skip
    assert h["contact"].all()
    assert v_rms <= 0.05
    assert np.all(rp_rms <= 0.5)
    assert yaw_drift <= 1.0
    assert drift <= 0.02


def test_learns_a_roll_pitch_gyro_bias_standing(robot: RobotModel) -> None:
    """A MEMS-class turn-on bias (3e-3 rad/s per axis): its roll and pitch components are
    learnt, so the tilt error vanishes; its yaw component is not observable and is not."""
    params = SensingParams(imu=ImuParams(gyro_bias_init=3e-3))
    h = run(robot, Motion(duration=40.0, still=True), params, seed=5)
    bias, learnt = h["gyro_bias_true"], h["gyro_bias"]
    print(f"gyro bias {bias}, estimate {learnt}")
    assert np.abs(bias[0:2]).min() > 5e-4  # the draw is large enough to test
    np.testing.assert_allclose(learnt[0:2], bias[0:2], rtol=0.1)
    assert abs(learnt[2]) < 0.1 * abs(bias[2])
    tilt = np.degrees(np.abs(h["rpy_est"][-1000:, 0:2] - h["rpy"][-1000:, 0:2])).max()
    assert tilt < 0.05


def test_the_acceleration_bias_state_takes_out_the_tilt_errors_leak(robot: RobotModel) -> None:
    """Standing while the attitude filter learns a roll/pitch gyro bias, its tilt error leaks
    gravity into the velocity prediction; the world acceleration bias state takes it up."""
    motion = Motion(duration=20.0, still=True)

    def final_error(walk: float) -> float:
        params = SensingParams(imu=ImuParams(gyro_bias_init=3e-3),
                               estimator=EstimatorParams(world_accel_bias_walk=walk))  # fmt: skip
        h = run(robot, motion, params, seed=5)
        return float(np.linalg.norm(h["p_est"][-1] - h["p"][-1]))

    with_state, without = final_error(EstimatorParams().world_accel_bias_walk), final_error(0.0)
    print(f"position error after 20 s: {1e3 * with_state:.1f} mm, without the state "
          f"{1e3 * without:.1f} mm")  # fmt: skip
    assert without > 0.08  # the leak is there to be taken out (measured: 102 mm)
    assert with_state < 0.4 * without  # (measured: 28 mm)


def test_same_seed_same_estimate(robot: RobotModel) -> None:
    motion = Motion(duration=0.3)
    a, b = run(robot, motion, SensingParams(), 11), run(robot, motion, SensingParams(), 11)
    c = run(robot, motion, SensingParams(), 12)
    assert np.array_equal(a["q_est"], b["q_est"]) and np.array_equal(a["v_est_all"], b["v_est_all"])
    assert not np.array_equal(a["q_est"], c["q_est"])
