"""Base state from the IMU and the legs: attitude filter, velocity Kalman filter, position.

One compiled step per tick ``dt`` [s] (after the first, which only sets the outputs):

1. Attitude, explicit complementary filter on SO(3) (Mahony, Hamel, Pflimlin 2008, with bias):
   ``u = R̂ᵀ e_z`` the estimated "up" in the base frame, ``f_m`` the specific force,
   ``e = w (f_m / |f_m|) × u`` with ``w = max(0, 1 − ||f_m| − g| / accel_gate)``;
   ``b̂ ← b̂ − k_i e dt`` (clamped to ``±bias_limit``), ``ω̂ = ω_m − b̂``,
   ``q̂ ← q̂ ⊗ exp((ω̂ + k_p e) dt / 2)``. ``e`` is orthogonal to "up", so only the roll and
   pitch axes' gyro biases are estimated; yaw is the integrated gyro.
2. Velocity prediction, world frame: ``v ← v + (R̂ f_m + g_w − b) dt`` with ``b`` a world
   acceleration bias (random walk ``world_accel_bias_walk``): the accelerometer's bias and,
   mostly, gravity leaking through the attitude's tilt error (1 mrad of pitch is 10 mm/s²).
   ``(v, b)`` per axis is a two-state Kalman filter, ``F = [[1, −dt], [0, 1]]``, process noise
   ``diag(σ_a², σ_b²) dt``, the covariance ``[[P_vv, P_vb], [P_vb, P_bb]]`` shared by the three
   axes. Without ``b``, a trot in place drifted 0.8 mm/s: its legs' odometry was biased by
   only 0.1 mm/s, the prediction by −9.4 mm/s² (a mean pitch error of 1.0 mrad).
3. Leg kinematics with ``g_b = R̂ᵀ g_w`` and contact flags from the joint torques
   (:mod:`~sag_app.sensing.contact`).
4. Leg odometry, one update per foot in contact. The foot sphere (radius r) rolls on the
   ground: its centre moves at ``ω_s × (r u)``, ``ω_s = ω̂ + Σ_k a_k q̇_k`` the shank's angular
   velocity and ``u = R̂ᵀ e_z`` "up", so ``v_b,i = −(J_i q̇_i + ω̂ × p_i) + ω_s × (r u)``,
   ``z_i = R̂ v_b,i``. The residual ``z_i − v`` is clipped to length ``odometry_gate`` (a
   slipping or just-landed foot moves the estimate by a bounded step, and a wrong estimate
   still recovers), then ``S = P_vv + σ_o²``, ``v ← v + (P_vv / S) r``,
   ``b ← b + (P_vb / S) r`` and the covariance's update. The covariance is isotropic
   (identity measurement and isotropic noises), so these scalar gains are the full linear
   Kalman filter on the three axes.
5. Position: ``p ← p + v dt``; then the height ``p_z ← p_z + (dt / τ_h) (z_s − p_z)`` with
   ``z_s`` the mean over the stance feet of ``r − (R̂ p_i)_z`` (the base height above a flat
   floor at ``z = 0`` that the feet touch; ``r`` the foot radius).

Outputs in :class:`~sag_app.robot.state.RobotState`'s conventions: ``q = [p (3), quat xyzw
(4), joints]``, ``v = [R̂ᵀ v (3), ω̂ (3), joint rates]`` (base twist in the base frame).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.robot.model import RobotModel
from sag_app.sensing.contact import contact_update
from sag_app.sensing.leg_kinematics import LegKinematics, legs_update
from sag_app.sensing.params import ContactParams, EstimatorParams
from sag_app.sensing.quat import quat_integrate, quat_to_mat

__all__ = ["BaseEstimator"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.intp]
P0 = 1e-4  # initial velocity variance [m²/s²]: a robot starts at rest and knows it


class BaseEstimator:
    """Base pose and twist, contact flags, from the IMU and joint measurements at 1 kHz.

    Attributes:
        q: (7 + nj,) estimated configuration, pinocchio conventions.
        v: (6 + nj,) estimated velocity, pinocchio conventions.
        contact: (4,) bool, estimated foot contacts FL, FR, RL, RR.
        force_w: (4, 3) estimated ground forces on the feet, world-aligned [N].
        gyro_bias: (3,) estimated gyro bias [rad/s] (a view on the filter state).
        kin: the leg kinematics (feet, Jacobians, gravity torques of the last update).
    """

    def __init__(
        self,
        params: EstimatorParams,
        contact: ContactParams,
        kinematics: LegKinematics,
        leg_joints: IntArray,
        n_joints: int,
        dt: float,
        gravity_w: FloatArray | tuple[float, float, float] = (0.0, 0.0, -9.81),
    ) -> None:
        """Args:
        params: filter gains.
        contact: contact thresholds.
        kinematics: the legs' chains.
        leg_joints: (4, 3) index of each leg joint in the joint vector (``q[7:]``).
        n_joints: length of the joint vector.
        dt: tick [s].
        gravity_w: gravity in the world [m/s²].
        """
        p = params
        self.kin = kinematics
        self._g_w = np.array(gravity_w, dtype=np.float64)
        self._k = np.array([p.kp_att, p.ki_att, p.accel_gate, p.accel_process_noise**2,
                            p.odometry_noise**2, p.odometry_gate, p.bias_limit, dt,
                            float(np.linalg.norm(self._g_w)),
                            dt / p.height_time_constant_s,
                            p.world_accel_bias_walk**2])  # fmt: skip
        self._thresholds = np.array([contact.force_on, contact.force_off, contact.prior_shift])
        self._legs = np.ascontiguousarray(leg_joints, dtype=np.intp)
        # quat wxyz, gyro bias, v_w, p_w, P_vv, started, acceleration bias b_w, P_vb, P_bb
        self._x = np.zeros(20)
        self._rot = np.zeros((3, 3))
        self._no_prior = np.ones(4, dtype=np.bool_)
        self.q = np.zeros(7 + n_joints)
        self.v = np.zeros(6 + n_joints)
        self.contact = np.ones(4, dtype=np.bool_)
        self.force_w = np.zeros((4, 3))
        self.gyro_bias = self._x[4:7]
        self.reset(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))

    @classmethod
    def for_robot(
        cls,
        robot: RobotModel,
        params: EstimatorParams,
        contact: ContactParams,
        dt: float | None = None,
    ) -> BaseEstimator:
        """The estimator of ``robot`` (chains from its MuJoCo model, joints in pinocchio order);
        ``dt`` defaults to the model's timestep."""
        mj = robot.mj
        tick = float(mj.opt.timestep) if dt is None else dt
        legs = np.asarray(robot.index.leg_q) - 7
        return cls(params, contact, LegKinematics.from_model(mj), legs, robot.pin.nq - 7, tick,
                   np.array(mj.opt.gravity))  # fmt: skip

    def reset(self, q0: FloatArray) -> None:
        """Start at the pose of ``q0`` (``[p (3), quat xyzw (4), ...]``), at rest, standing,
        bias zero. The next :meth:`update` only sets the outputs."""
        x = self._x
        x[:] = 0.0
        x[0], x[1:4] = q0[6], q0[3:6]
        x[0:4] /= math.sqrt(float(np.dot(x[0:4], x[0:4])))
        x[10:13] = q0[0:3]
        x[13] = P0
        self.contact[:] = True

    def update(
        self, imu: FloatArray, joints: FloatArray, expected_stance: BoolArray | None = None
    ) -> None:
        """One tick.

        Args:
            imu: (6,) gyro [rad/s] and specific force [m/s²], base frame (``ImuModel.out``).
            joints: (3, nj) measured joint positions, velocities and torques
                (``JointSensors.out``).
            expected_stance: optional (4,) bool, the gait's scheduled stance (contact prior).
        """
        prior = self._no_prior if expected_stance is None else expected_stance
        kin = self.kin
        _step(imu, joints, self._x, self._k, self._g_w, kin.chain, kin.foot, kin.foot_radius,
              self._legs, kin.p_feet, kin.jac, kin.tau_g, kin.axes, self._thresholds,
              prior, expected_stance is not None, self.force_w, self.contact, self._rot,
              self.q, self.v)  # fmt: skip


@kernel
def _step(
    imu: FloatArray, joints: FloatArray, x: FloatArray, k: FloatArray, g_w: FloatArray,
    chain: FloatArray, foot: FloatArray, radius: FloatArray, legs: IntArray, p_feet: FloatArray,
    jac: FloatArray, tau_g: FloatArray, axes: FloatArray, thresholds: FloatArray,
    prior: BoolArray, use_prior: bool, force_w: FloatArray, contact: BoolArray,
    rot: FloatArray, q_out: FloatArray, v_out: FloatArray,
) -> None:  # fmt: skip
    """Steps 1-5 of the module doc, in place."""
    dt = k[7]
    started = x[14] > 0.5
    if started:
        _attitude(imu, x, k, rot, dt)
    quat_to_mat(x[0:4], rot)
    if started:
        for r in range(3):
            a = rot[r, 0] * imu[3] + rot[r, 1] * imu[4] + rot[r, 2] * imu[5] + g_w[r] - x[15 + r]
            x[7 + r] += a * dt
        p_vv, p_vb, p_bb = x[13], x[18], x[19]
        x[13] = p_vv - 2.0 * dt * p_vb + dt * dt * p_bb + k[3] * dt
        x[18] = p_vb - dt * p_bb
        x[19] = p_bb + k[10] * dt
    g_b = np.empty(3)
    for r in range(3):
        g_b[r] = rot[0, r] * g_w[0] + rot[1, r] * g_w[1] + rot[2, r] * g_w[2]
    legs_update(chain, foot, joints[0], legs, g_b, p_feet, jac, tau_g, axes)
    contact_update(jac, tau_g, joints[2], legs, rot, prior, use_prior, thresholds, force_w, contact)
    wx, wy, wz = imu[0] - x[4], imu[1] - x[5], imu[2] - x[6]
    for i in range(4):
        if contact[i]:
            _odometry(joints[1], legs[i], jac[i], axes[i], p_feet[i], radius[i], wx, wy, wz,
                      rot, x, k)  # fmt: skip
    if started:
        for r in range(3):
            x[10 + r] += x[7 + r] * dt
        _stance_height(p_feet, radius, contact, rot, x, k[9])
    x[14] = 1.0
    _outputs(x, rot, joints, wx, wy, wz, q_out, v_out)


@kernel
def _stance_height(
    p_feet: FloatArray, radius: FloatArray, contact: BoolArray, rot: FloatArray, x: FloatArray,
    gain: float,
) -> None:  # fmt: skip
    """Step 5b: the base height towards the stance feet's on the flat floor (``z = 0``)."""
    n, z = 0, 0.0
    for i in range(4):
        if contact[i]:
            f = p_feet[i]
            z += radius[i] - (rot[2, 0] * f[0] + rot[2, 1] * f[1] + rot[2, 2] * f[2])
            n += 1
    if n > 0:
        x[12] += gain * (z / n - x[12])


@kernel
def _attitude(imu: FloatArray, x: FloatArray, k: FloatArray, rot: FloatArray, dt: float) -> None:
    """Step 1: bias and quaternion of the complementary filter, in place."""
    quat_to_mat(x[0:4], rot)
    fx, fy, fz = imu[3], imu[4], imu[5]
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    w = max(0.0, 1.0 - abs(fn - k[8]) / k[2]) / fn if fn > 1e-6 else 0.0
    ux, uy, uz = rot[2, 0], rot[2, 1], rot[2, 2]
    ex, ey, ez = w * (fy * uz - fz * uy), w * (fz * ux - fx * uz), w * (fx * uy - fy * ux)
    lim = k[6]
    x[4] = min(lim, max(-lim, x[4] - k[1] * ex * dt))
    x[5] = min(lim, max(-lim, x[5] - k[1] * ey * dt))
    x[6] = min(lim, max(-lim, x[6] - k[1] * ez * dt))
    kp = k[0]
    quat_integrate(x[0:4], imu[0] - x[4] + kp * ex, imu[1] - x[5] + kp * ey,
                   imu[2] - x[6] + kp * ez, dt)  # fmt: skip


@kernel
def _odometry(
    dq: FloatArray, idx: IntArray, J: FloatArray, axes: FloatArray, p: FloatArray, r: float,
    wx: float, wy: float, wz: float, rot: FloatArray, x: FloatArray, k: FloatArray,
) -> None:  # fmt: skip
    """Step 4 for one stance foot: clipped Kalman update of ``v`` (``x[7:10]``), ``b``
    (``x[15:18]``) and the covariance (``x[13], x[18], x[19]``)."""
    d0, d1, d2 = dq[idx[0]], dq[idx[1]], dq[idx[2]]
    s0 = wx + axes[0, 0] * d0 + axes[1, 0] * d1 + axes[2, 0] * d2  # shank angular velocity
    s1 = wy + axes[0, 1] * d0 + axes[1, 1] * d1 + axes[2, 1] * d2
    s2 = wz + axes[0, 2] * d0 + axes[1, 2] * d1 + axes[2, 2] * d2
    u0, u1, u2 = r * rot[2, 0], r * rot[2, 1], r * rot[2, 2]  # r "up", base frame
    vb0 = s1 * u2 - s2 * u1 - (J[0, 0] * d0 + J[0, 1] * d1 + J[0, 2] * d2 + wy * p[2] - wz * p[1])
    vb1 = s2 * u0 - s0 * u2 - (J[1, 0] * d0 + J[1, 1] * d1 + J[1, 2] * d2 + wz * p[0] - wx * p[2])
    vb2 = s0 * u1 - s1 * u0 - (J[2, 0] * d0 + J[2, 1] * d1 + J[2, 2] * d2 + wx * p[1] - wy * p[0])
    r0 = rot[0, 0] * vb0 + rot[0, 1] * vb1 + rot[0, 2] * vb2 - x[7]
    r1 = rot[1, 0] * vb0 + rot[1, 1] * vb1 + rot[1, 2] * vb2 - x[8]
    r2 = rot[2, 0] * vb0 + rot[2, 1] * vb1 + rot[2, 2] * vb2 - x[9]
    norm = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if norm > k[5]:
        scale = k[5] / norm
        r0, r1, r2 = r0 * scale, r1 * scale, r2 * scale
    s = x[13] + k[4]
    gain, gain_b = x[13] / s, x[18] / s
    x[7] += gain * r0
    x[8] += gain * r1
    x[9] += gain * r2
    x[15] += gain_b * r0
    x[16] += gain_b * r1
    x[17] += gain_b * r2
    x[19] -= x[18] * gain_b
    x[18] *= 1.0 - gain
    x[13] *= 1.0 - gain


@kernel
def _outputs(
    x: FloatArray, rot: FloatArray, joints: FloatArray,
    wx: float, wy: float, wz: float, q_out: FloatArray, v_out: FloatArray,
) -> None:  # fmt: skip
    """``q``, ``v`` in pinocchio's conventions from the filter state and the joints."""
    for r in range(3):
        q_out[r] = x[10 + r]
        v_out[r] = rot[0, r] * x[7] + rot[1, r] * x[8] + rot[2, r] * x[9]
    q_out[3], q_out[4], q_out[5], q_out[6] = x[1], x[2], x[3], x[0]
    v_out[3], v_out[4], v_out[5] = wx, wy, wz
    for j in range(joints.shape[1]):
        q_out[7 + j] = joints[0, j]
        v_out[6 + j] = joints[1, j]
