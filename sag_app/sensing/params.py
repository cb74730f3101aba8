"""Figures of the sensor models and gains of the estimators (one ``[sensing]`` scenario table).

Every default is a datasheet figure or a typical one, with its source beside it. Where a figure
could not be checked against a primary document it says "typical, unverified".

* IMU: HyQ and HyQReal carry a KVH 1775 (fibre-optic gyros, MEMS accelerometers; its technical
  manual, KVH 54-0938, confirms the sensor types and the 1-5000 Hz output rate). The noise
  figures below (ARW 0.012 deg/sqrt(h), gyro bias instability 0.05 deg/h, accelerometer noise
  0.12 mg/sqrt(Hz), accelerometer bias instability 0.05 mg) are the commonly quoted 1775
  figures: typical, unverified (the manual's performance table was not retrieved).
* Joint encoders, torque sensing and the gripper: typical, unverified (stated per field).

The dataclasses check their ranges in ``__post_init__`` (so a direct construction is checked
as well as a TOML table read by :func:`sag_app.config.build`), raising
:class:`~sag_app.errors.ConfigError` with the dotted key, the value and the valid range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sag_app.config import check_ranges, param
from sag_app.errors import ConfigError
from sag_app.vision.rgbd_noise_params import CameraNoiseParams

__all__ = [
    "ContactParams",
    "EstimatorParams",
    "GripperSensorParams",
    "ImuParams",
    "JointSensorParams",
    "SensingParams",
]

G0 = 9.80665  # standard gravity [m/s^2]: 1 mg = 9.80665e-3 m/s^2
_DEG = math.pi / 180.0
_ARW = 0.012 * _DEG / 60.0  # 0.012 deg/sqrt(h) = 3.49e-6 rad/s/sqrt(Hz)
_GYRO_BI = 0.05 * _DEG / 3600.0  # 0.05 deg/h = 2.42e-7 rad/s
_ACC_ND = 0.12e-3 * G0  # 0.12 mg/sqrt(Hz) = 1.18e-3 m/s^2/sqrt(Hz)
_ACC_BI = 0.05e-3 * G0  # 0.05 mg = 4.90e-4 m/s^2


@dataclass(frozen=True)
class ImuParams:
    """Gyro and accelerometer of the base IMU (KVH 1775 class), sampled every tick.

    Bias random walks: the density is chosen so that the 1-sigma bias change over one hour
    equals the bias instability (a random-walk stand-in for the flicker floor: our choice).
    The turn-on biases are the residual after a standing start-up calibration, of the order
    of the bias instability (our choice).
    """

    gyro_noise_density: float = param(
        _ARW, lo=0.0, hi=1e-2, doc="gyro white noise (ARW 0.012 deg/sqrt(h)) [rad/s/sqrt(Hz)]"
    )
    gyro_bias_walk: float = param(
        _GYRO_BI / 60.0, lo=0.0, hi=1e-2, doc="gyro bias random walk [rad/s/sqrt(s)]"
    )
    gyro_bias_init: float = param(
        _GYRO_BI, lo=0.0, hi=0.1, doc="1-sigma turn-on gyro bias per axis [rad/s]"
    )
    accel_noise_density: float = param(
        _ACC_ND, lo=0.0, hi=1.0, doc="accelerometer white noise (0.12 mg/sqrt(Hz)) [m/s^2/sqrt(Hz)]"
    )
    accel_bias_walk: float = param(
        _ACC_BI / 60.0, lo=0.0, hi=1.0, doc="accelerometer bias random walk [m/s^2/sqrt(s)]"
    )
    accel_bias_init: float = param(
        _ACC_BI, lo=0.0, hi=1.0, doc="1-sigma turn-on accelerometer bias per axis [m/s^2]"
    )

    def __post_init__(self) -> None:
        check_ranges(self, "sensing.imu")


@dataclass(frozen=True)
class JointSensorParams:
    """Leg and arm joint encoders and torque sensing.

    Encoders: HyQReal joints carry an absolute and an incremental encoder; 2^-17 rev
    (4.8e-5 rad) is a typical resolution of such a pair (typical, unverified); the Gen3
    actuators report positions with a comparable resolution (2^-18 rev, typical, unverified).
    The joint velocity is the finite difference of the measured positions through a first-order
    low-pass at ``velocity_cutoff_hz`` (not a noisy copy of the true rate).
    Torques: HyQReal legs sense torque from the actuators' load cells / pressures, ~1 N m rms
    on a 150-250 N m range (typical, unverified); Gen3 joints have torque sensors, 0.1-0.3 N m
    rms typical (typical, unverified: 0.2 N m).
    Spike detector: a reading is believed if the joint could have reached it at
    ``spike_speed_margin`` times its rated speed (legs 12 rad/s, Gen3 J1-4 1.3963, J5-7 1.2218
    rad/s, URDF limits). The margin is 3 because the simulated arm is not speed-limited: in
    sag_bottle its J1 reaches 3.1 rad/s, J2 2.7 rad/s (measured, true rates; the legs 5.9 rad/s).
    """

    leg_encoder_bits: int = param(17, lo=8, hi=24, doc="leg encoder counts per rev = 2**bits")
    arm_encoder_bits: int = param(18, lo=8, hi=24, doc="arm encoder counts per rev = 2**bits")
    encoder_noise_lsb: float = param(
        0.3, lo=0.0, hi=100.0, doc="white electrical noise before quantisation [LSB rms]"
    )
    velocity_cutoff_hz: float = param(
        100.0, lo=1.0, hi=1000.0, doc="first-order low-pass on the position difference [Hz]"
    )
    leg_torque_noise: float = param(1.0, lo=0.0, hi=50.0, doc="leg joint torque noise [N m rms]")
    arm_torque_noise: float = param(0.2, lo=0.0, hi=10.0, doc="arm joint torque noise [N m rms]")
    leg_rated_speed: float = param(12.0, lo=0.1, hi=100.0, doc="leg joints' rated speed [rad/s]")
    arm_rated_speed: tuple[float, float] = param(
        (1.3963, 1.2218), lo=0.01, hi=100.0, doc="arm joints 1-4, 5-7 rated speed [rad/s]"
    )
    spike_speed_margin: float = param(
        3.0, lo=1.0, hi=100.0, doc="spike detector: allowed speed / rated speed"
    )
    spike_hold_ticks: int = param(
        5, lo=0, hi=1000, doc="spike detector: readings rejected in a row before one is believed"
    )

    def __post_init__(self) -> None:
        check_ranges(self, "sensing.joints")


@dataclass(frozen=True)
class GripperSensorParams:
    """Finger position and motor force (from the motor current) of the two-finger gripper.

    A Robotiq 2F-85 reports its opening as an 8-bit register over the 85 mm stroke (0.33 mm
    per count, 0.17 mm per finger) and its motor current as an 8-bit register; the force noise
    figure is typical, unverified.
    """

    finger_resolution: float = param(
        0.0425 / 255.0, lo=0.0, hi=0.01, doc="finger position quantum (0 = none) [m]"
    )
    finger_noise: float = param(0.0, lo=0.0, hi=0.01, doc="finger position noise [m rms]")
    finger_force_noise: float = param(0.5, lo=0.0, hi=50.0, doc="finger force noise [N rms]")
    #: the 2F-85 closes at 0.02-0.15 m/s, but a simulated finger hitting the bottle moves at up
    #: to 2.6 m/s for a tick (measured in sag_bottle): the spike detector allows for that
    finger_rated_speed: float = param(
        1.0, lo=0.001, hi=10.0, doc="finger speed the spike detector allows for [m/s]"
    )

    def __post_init__(self) -> None:
        check_ranges(self, "sensing.gripper")


@dataclass(frozen=True)
class ContactParams:
    """Foot contact from the joint torques: hysteresis on the vertical ground force.

    The robot weighs ~1370 N: ~340 N per foot standing, ~690 N per stance foot trotting; a
    swinging leg's own inertia shows as tens of N (the estimate neglects it), hence the
    thresholds (our choice). With the gait's expected stance as a prior, the "on" threshold of
    a leg expected in stance is lowered by ``prior_shift`` and raised for a leg expected in
    swing (the "off" threshold likewise).
    """

    force_on: float = param(100.0, lo=0.0, hi=5000.0, doc="contact made above [N]")
    force_off: float = param(50.0, lo=0.0, hi=5000.0, doc="contact lost below [N]")
    prior_shift: float = param(40.0, lo=0.0, hi=5000.0, doc="threshold shift by the prior [N]")

    def __post_init__(self) -> None:
        check_ranges(self, "sensing.contact")
        if self.force_off >= self.force_on:
            raise ConfigError(
                f"sensing.contact: force_off {self.force_off} must be < force_on {self.force_on}"
            )
        if self.prior_shift >= self.force_off:
            raise ConfigError(
                f"sensing.contact: prior_shift {self.prior_shift} must be < force_off "
                f"{self.force_off} (an expected-stance threshold must stay positive)"
            )


@dataclass(frozen=True)
class EstimatorParams:
    """Gains of the base estimator (our choices, tuned on the tests' trajectories).

    Attitude: explicit complementary filter on SO(3) (Mahony et al. 2008) with gain ``kp_att``
    on the accelerometer's gravity direction and ``ki_att`` on the gyro bias; the correction is
    faded out linearly as the specific force norm leaves g by ``accel_gate``. Velocity: a
    Kalman filter with the IMU acceleration as input (white acceleration noise density
    ``accel_process_noise``), a world acceleration bias as a second state (random walk
    ``world_accel_bias_walk``: it takes up the tilt error's leak of gravity), and one
    leg-odometry update per stance foot (``odometry_noise`` rms), its residual clipped to the
    length ``odometry_gate``. The IMU (fibre-optic gyro,
    low-noise accelerometer) is trusted over ~0.1 s and the legs much less, whose odometry is
    corrupted by touchdowns and slip: on a MuJoCo trot at 0.3 m/s, σ_o = 0.3 m/s with
    σ_a = 0.1 halved the velocity error of σ_o = 0.05, σ_a = 0.5 (measured). Height: the base
    height is pulled towards the one the stance feet give on a flat floor at z = 0 (the floor the
    trunk controller's height reference is measured from) with the time constant
    ``height_time_constant_s``.
    """

    kp_att: float = param(0.3, lo=0.0, hi=100.0, doc="gravity-direction gain [rad/s]")
    ki_att: float = param(
        0.0225, lo=0.0, hi=100.0, doc="gyro bias gain, kp_att^2 / 4: critically damped [rad/s^2]"
    )
    accel_gate: float = param(3.0, lo=0.01, hi=100.0, doc="|f| - g fading the correction [m/s^2]")
    accel_process_noise: float = param(
        0.1, lo=1e-6, hi=100.0, doc="velocity process noise [m/s^2/sqrt(Hz)]"
    )
    world_accel_bias_walk: float = param(
        0.1, lo=0.0, hi=10.0, doc="world acceleration bias random walk [m/s^2/sqrt(s)]; 0: none"
    )
    odometry_noise: float = param(0.3, lo=1e-6, hi=10.0, doc="leg odometry noise [m/s rms]")
    odometry_gate: float = param(0.3, lo=1e-3, hi=100.0, doc="odometry residual clip [m/s]")
    bias_limit: float = param(0.05, lo=0.0, hi=1.0, doc="clamp of the gyro bias estimate [rad/s]")
    height_time_constant_s: float = param(
        0.1, lo=1e-3, hi=100.0, doc="base height pulled to the stance feet's over this [s]"
    )

    def __post_init__(self) -> None:
        check_ranges(self, "sensing.estimator")


@dataclass(frozen=True)
class SensingParams:
    """The ``[sensing]`` table. ``ideal = true`` keeps the controllers on the true state
    (today's behaviour); the sensor and estimator figures are then unused."""

    ideal: bool = param(False, doc="controllers read the true state (no sensing)")
    imu: ImuParams = param(ImuParams())
    joints: JointSensorParams = param(JointSensorParams())
    gripper: GripperSensorParams = param(GripperSensorParams())
    estimator: EstimatorParams = param(EstimatorParams())
    contact: ContactParams = param(ContactParams())
    camera: CameraNoiseParams = param(
        CameraNoiseParams(), doc="the RGB-D camera's noise, invalid pixels and dropped frames"
    )
