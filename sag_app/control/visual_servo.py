"""The IBVS loop (paper Sec. III-B, eqs. 9-13) as a sim handler, at the camera rate.

On each new :class:`~sag_app.vision.camera_model.RgbdFrame` of the
:class:`~sag_app.sim.camera.CameraSensor` (this handler must come after it in the handler list):
detect the blue target, form ``e = [x, y, (R_cb)_zx]`` (eqs. 9-11) and the interaction matrix
(Z from the depth image), compute the wrist joint rates (eqs. 12-13, or the exact
feature-Jacobian law, ``IbvsParams.law``) with the camera Jacobian at the render-time state.
Every 1 ms tick the rates are integrated into ``q_wr_d`` (eq. 13, joint limits and rate bound in
:class:`WristReferenceIntegrator`) and ``ArmReference(wrist_mode=IBVS, q_wr_d, qd_wr_d)`` is
written into the References. Being a handler on the sim thread, it is deterministic in lockstep.

Between frames the last rate is held (zero-order hold of the *velocity*, as a real 30 Hz vision
loop feeding a 1 kHz joint controller does): ``q_wr_d`` is then a continuous ramp whose slope is
exactly the ``q̇_wr_d`` fed to eq. 8, so the joint impedance tracks it without the 33 ms steps
(and the velocity-reference mismatch) of holding ``q_wr_d``; per frame the error shrinks by
``(1 − λ T) = 0.9`` for λ = 3, T = 1/30 s, close to ``exp(−λ T)``. ``hold_rate_between_frames =
false`` instead applies each frame's step ``q̇ T`` at once and holds ``q_wr_d`` (``q̇_wr_d = 0``)
until the next frame (with compensation on, that is only sampled at 30 Hz). A lost target holds
the reference.

Optional (``compensate_camera_motion``): the features also move because the Shelbow and the base
move the camera. That part, ``ė_o = L ξ_o`` with ``ξ_o`` the camera twist produced by all
non-wrist joints (the roll row uses the camera rotation relative to the base), is measured at
1 kHz from the joint and base velocities, and cancelled by ``q̇_c = −(L J_wr,c)⁺ ė_o``. While the
target is lost it keeps running on the last interaction matrix, holding the line of sight to
where the target was last seen (dead reckoning); the IBVS rate itself is then zero.

In ``COUPLED`` mode (the baseline) the same law runs on all 7 joints and writes an
:class:`~sag_app.control.arm.ArmJointTarget` instead.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sag_app.control.arm import ArmJointTarget
from sag_app.control.arm_params import ArmMode, IbvsLaw, IbvsParams
from sag_app.control.references import WristMode
from sag_app.errors import ConfigError
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel
from sag_app.robot.names import CAMERA
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Handler, Simulation
from sag_app.vision import ibvs
from sag_app.vision.camera_model import R_MJCAM_OPT, Intrinsics, RgbdFrame
from sag_app.vision.detector import ColourDetector, Detection, DetectorConfig
from sag_app.vision.wrist_reference import WristLimits, WristReferenceIntegrator

__all__ = ["ServoSample", "VisualServo"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True, slots=True)
class ServoSample:
    """One processed frame.

    Attributes:
        t: frame time [s]; visible: target detected; e: features (3,) (NaN if not visible);
        depth: Z [m]; qdot: commanded joint rates (n,) [rad/s].
    """

    t: float
    visible: bool
    e: FloatArray
    depth: float
    qdot: FloatArray


class VisualServo(Handler):
    """IBVS on the wrist (or, coupled, on the whole arm) at the camera rate.

    Args:
        robot: the loaded robot.
        params: IBVS gains and switches.
        camera: the camera sensor handler (placed before this one).
        mode: decoupled (wrist only, the paper) or coupled (7 joints, baseline).
        joint_target: the arm controller's 7-joint target, required in coupled mode.
        detector: detector thresholds (default: the blue target).
        active: servo from the start; see :meth:`activate` / :meth:`deactivate`.
        dynamics: the whole-body controller's :class:`RobotDynamics` (updated at ``sim.state``
            every tick): the 1 kHz compensation reads its camera Jacobian rather than running
            kinematics of its own. Frames use their own, at the render-time joints.

    Attributes:
        last_detection: the last detection (None before the first frame).
        last_features: the last feature error (3,), NaN when not visible.
        samples: one :class:`ServoSample` per processed frame.
    """

    def __init__(
        self,
        robot: RobotModel,
        params: IbvsParams,
        camera: CameraSensor,
        mode: ArmMode = ArmMode.DECOUPLED,
        joint_target: ArmJointTarget | None = None,
        detector: DetectorConfig | None = None,
        active: bool = True,
        *,
        dynamics: RobotDynamics,
    ) -> None:
        if mode is ArmMode.COUPLED and joint_target is None:
            raise ConfigError("coupled IBVS needs the arm controller's joint_target")
        ix = robot.index
        self.robot, self.params, self.camera, self.mode = robot, params, camera, mode
        self.joint_target = joint_target
        self.dynamics = dynamics
        self._detector_config = detector
        self._detector: ColourDetector | None = None
        self._data = robot.pin.createData()
        self._q, self._v = np.zeros(robot.pin.nq), np.zeros(robot.pin.nv)
        coupled = mode is ArmMode.COUPLED
        self._servo_v = np.asarray(ix.arm_v if coupled else ix.wrist_v)
        self._servo_q = np.asarray(ix.arm_q if coupled else ix.wrist_q)
        self.integrator = WristReferenceIntegrator(self._limits(), self._q[self._servo_q])
        self._qdot_frame = np.zeros(len(self._servo_v))
        self._qdot = np.zeros(len(self._servo_v))
        self._zero = np.zeros(len(self._servo_v))
        self._step_pending = False
        self._L = np.zeros((3, 6))
        self._L_valid = False
        self._last_frame_t = -np.inf
        self._active, self._needs_reset = active, True
        self._dt = 0.001
        self.last_detection: Detection | None = None
        self.last_features = np.full(3, np.nan)
        self.samples: list[ServoSample] = []

    def _limits(self) -> WristLimits:
        lo = self.robot.pin.lowerPositionLimit[self._servo_q]
        hi = self.robot.pin.upperPositionLimit[self._servo_q]
        rate = self.params.max_rate
        return WristLimits(tuple(lo), tuple(hi), self.params.limit_margin, rate)

    @property
    def active(self) -> bool:
        """The servo writes the wrist references."""
        return self._active

    def activate(self) -> None:
        """Start servoing; the reference restarts from the measured joints at the next tick."""
        if not self._active:
            self._active, self._needs_reset = True, True

    def deactivate(self) -> None:
        """Stop writing references; frames are still detected (``last_detection`` stays current)."""
        self._active = False

    def open(self, sim: Simulation) -> None:
        """Build the detector for the camera's image size."""
        p = self.camera.params
        intrinsics = Intrinsics.from_mujoco(sim.model, CAMERA, p.width, p.height)
        self._detector = ColourDetector(intrinsics, self._detector_config)
        self._dt = sim.dt

    def after_step(self, sim: Simulation) -> None:
        """Process a new frame if there is one, then integrate and write the references."""
        frame = self.camera.latest
        new_frame = frame is not None and frame.t > self._last_frame_t
        if not (self._active or new_frame):
            return
        reset = self._active and self._needs_reset
        if reset or new_frame:  # the measured joints (the state the frame was rendered at)
            self.robot.mj_to_pin(sim.data.qpos, sim.data.qvel, self._q, self._v)
        if reset:
            self.integrator.reset(self._q[self._servo_q])
            self._qdot_frame.fill(0.0)
            self._step_pending, self._needs_reset = False, False
        if new_frame:
            assert frame is not None
            self._on_frame(frame)  # detect on every frame: the mission watches while searching
        if not self._active:
            return
        self._integrate(sim)
        self._write(sim)

    def _on_frame(self, frame: RgbdFrame) -> None:
        """Detection → features → joint rates (eqs. 9-13) at the render-time state."""
        assert self._detector is not None
        self._last_frame_t = frame.t
        pin.computeJointJacobians(self.robot.pin, self._data, self._q)
        pin.updateFramePlacements(self.robot.pin, self._data)
        R_wb = self._data.oMi[1].rotation
        det = self._detector.detect(frame, R_wb, self._data.oMi[1].translation)
        self.last_detection = det
        if not det.visible:  # hold; the compensation keeps the last L (dead reckoning)
            self._qdot_frame.fill(0.0)
            self.last_features = np.full(3, np.nan)
            self._record(frame.t, det)
            return
        R_cb = R_wb.T @ frame.R_wc
        e = ibvs.features(det, R_cb)  # eq. 11
        ibvs.stacked_interaction_matrix(det.x, det.y, det.depth, R_cb, out=self._L)  # eq. 10
        self._L_valid = True
        J = self._camera_jacobian()[:, self._servo_v]
        self._qdot_frame[:] = self._rates(e, J, frame.R_wc)
        self._step_pending = True
        self.last_features = e
        self._record(frame.t, det)

    def _rates(self, e: FloatArray, J: FloatArray, R_wc: FloatArray) -> FloatArray:
        p = self.params
        if p.law is IbvsLaw.FEATURE_JACOBIAN:
            return ibvs.wrist_joint_rates_from_features(e, self._L, J, R_wc, p.lam, p.damping)
        xi = ibvs.camera_twist(e, self._L, p.lam, p.damping)  # eq. 12
        return ibvs.wrist_joint_rates(J, R_wc, xi, p.damping)  # eq. 13

    def _camera_jacobian(self) -> FloatArray:
        frame = self.robot.index.frame_camera
        J: FloatArray = pin.getFrameJacobian(self.robot.pin, self._data, frame, _LWA)
        return J

    def _integrate(self, sim: Simulation) -> None:
        """Rate hold: integrate every tick; else one frame-period step per frame, then hold."""
        hold_rate = self.params.hold_rate_between_frames
        if not (hold_rate or self._step_pending):
            return
        np.copyto(self._qdot, self._qdot_frame)
        if self.params.compensate_camera_motion and self._L_valid:
            self._qdot += self._compensation(sim)
        dt = self._dt if hold_rate else 1.0 / self.camera.params.rate_hz
        self.integrator.step(self._qdot, dt)
        self._step_pending = False

    def _compensation(self, sim: Simulation) -> FloatArray:
        """``q̇_c = −(L J_s,c)⁺ ė_o``: cancel the feature motion ``ė_o`` of the other joints.

        With ``M = L blockdiag(R_wcᵀ, R_wcᵀ)``: ``ė_o = M (J v − J_s v_s)`` and the servo joints'
        feature Jacobian is ``M J_s``; the roll row counts rotation relative to the base.
        """
        dyn, v = self.dynamics, sim.state.v  # the controller's terms of this tick (sim.state)
        J = dyn.jacobian(self.robot.index.frame_camera)
        R_wc = dyn.frame_rotation(self.robot.index.frame_camera) @ R_MJCAM_OPT
        R_wb = dyn.data.oMi[1].rotation
        M = np.hstack([self._L[:, :3] @ R_wc.T, self._L[:, 3:] @ R_wc.T])
        J_s = J[:, self._servo_v]
        e_dot = M @ (J @ v - J_s @ v[self._servo_v])
        e_dot[2] -= self._L[2, 3:] @ (R_wc.T @ (R_wb @ v[3:6]))
        A = M @ J_s
        out: FloatArray = -A.T @ np.linalg.solve(A @ A.T + 1e-8 * np.eye(3), e_dot)
        return out

    def _write(self, sim: Simulation) -> None:
        q_d = self.integrator.q_d
        qd_d = self.integrator.qdot_d if self.params.hold_rate_between_frames else self._zero
        if self.mode is ArmMode.COUPLED:
            assert self.joint_target is not None
            self.joint_target.set(q_d, qd_d)
            return
        sim.refs.arm = replace(
            sim.refs.arm, wrist_mode=WristMode.IBVS, q_wr_d=q_d.copy(), qd_wr_d=qd_d.copy()
        )

    def _record(self, t: float, det: Detection) -> None:
        e = self.last_features.copy()
        self.samples.append(ServoSample(t, det.visible, e, det.depth, self._qdot_frame.copy()))

    def in_fov_fraction(self) -> float:
        """Fraction of processed frames with the target visible (NaN before any frame)."""
        if not self.samples:
            return float("nan")
        return sum(s.visible for s in self.samples) / len(self.samples)
