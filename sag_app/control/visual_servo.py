"""Visual servoing as a layer of the whole-body controller (paper Sec. III-B, eqs. 9-13).

One pure layer, called by :class:`~sag_app.control.whole_body.WholeBodyController` every 1 ms
tick: (control input, arm reference, latest detection) → wrist joint targets ``(q_d, q̇_d)``
for the joint impedance of eq. 8. It reads no ``MjData``: the detections come from the camera
pipeline (rendered and detected elsewhere, delivered with the camera's latency), the kinematics
from the controller's :class:`~sag_app.robot.dynamics.RobotDynamics` of this tick.

* ``WristMode.IBVS``: on each new detection, ``e = [x, y, (R_cb)_zx]`` (eqs. 9-11) and the
  interaction matrix (Z from the depth image) give the wrist joint rates (eqs. 12-13, or the
  exact feature-Jacobian law, ``IbvsParams.law``), computed with the camera Jacobian of the
  tick the detection arrives in. Every tick the rate is integrated into ``q_wr_d`` (eq. 13,
  joint limits and rate bound in :class:`WristReferenceIntegrator`). Between frames the last
  rate is held (zero-order hold of the *velocity*, as a real 30 Hz vision loop feeding a 1 kHz
  joint controller does), so ``q_wr_d`` is a continuous ramp whose slope is the ``q̇_wr_d``
  fed to eq. 8; ``hold_rate_between_frames = false`` instead applies each frame's step
  ``q̇ T`` at once and holds ``q_wr_d``. A lost target holds the reference. Optional
  (``IbvsParams.edge_gain``): the point features' gain rises from λ, past half-way to the
  image's edge, to a multiple of λ at the edge.
* ``WristMode.LOOK``: the look-at law of :mod:`sag_app.control.look_at` on the reference's
  world point ``look_w``, evaluated at ``LOOK_RATE_HZ``, integrated the same way.

Entering IBVS or LOOK restarts the reference from the measured joints; staying in a mode never
does. Optional (``compensate_camera_motion``): the features also move because the Shelbow and
the base move the camera. That part, ``ė_o = L ξ_o``, with ``ξ_o`` the camera twist produced by
all non-wrist joints (the roll row uses the camera rotation relative to the base), is measured
at 1 kHz from the joint and base velocities and cancelled by ``q̇_c = −(L J_wr,c)⁺ ė_o``; while
the target is lost it keeps running on the last interaction matrix (dead reckoning).

In ``COUPLED`` mode (the baseline) the same laws run on all 7 arm joints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.control import ibvs
from sag_app.control.arm_params import ArmMode, IbvsLaw, IbvsParams, RateBound
from sag_app.control.fastmath import as_slice, solve3, solve_gram3
from sag_app.control.inputs import ControlInput
from sag_app.control.look_at import MAX_OFF_AXIS, MIN_AHEAD_M, MIN_DEPTH_M, look_features
from sag_app.control.references import ArmReference, WristMode
from sag_app.control.wrist_reference import (
    WristLimits,
    WristReferenceIntegrator,
    bounded_rate_kernel,
)
from sag_app.robot.model import RobotModel
from sag_app.vision.camera_model import R_MJCAM_OPT
from sag_app.vision.detector import Detection

__all__ = ["DetectionSource", "JointTarget", "ServoSample", "VisualServo"]

FloatArray = NDArray[np.float64]

LOOK_RATE_HZ = 100.0  # the look-at law is evaluated this often (its rate is held in between)
_SERVOED = (WristMode.IBVS, WristMode.LOOK)
TARGET_FRAMES_MAX = 1.6  # target motion from frames at most this many periods apart
TARGET_RATE_FILTER = 0.5  # the estimate keeps this much of its last value at each frame
TARGET_RATE_MAX = 4.0  # |ẋ_t|, |ẏ_t| bound [1/s]
EDGE_START = 0.5  # the edge gain rises from this fraction of the half image to its edge
MARGIN_FLOOR = 0.05  # the rate bound's point weights: margins floored at this share of the half
ROLL_GUARD = 0.3  # the roll row's weight reaches 1 at this roll error (about 17 degrees)
_OPT_SIGNS = np.diag(R_MJCAM_OPT).copy()  # R_MJCAM_OPT is diagonal: a column sign flip


class DetectionSource(Protocol):
    """Where the controller reads the camera's detections (the camera pipeline)."""

    @property
    def latest_detection(self) -> Detection | None:
        """The last detection delivered to the controller, or None before the first."""
        ...


@dataclass(frozen=True, slots=True)
class JointTarget:
    """Joint references of the servoed joints for eq. 8 (read-only views, valid one tick).

    Attributes:
        q_d: positions [rad] (n,); qd_d: rates [rad/s] (n,); n = 3 (wrist) or 7 (coupled).
    """

    q_d: FloatArray
    qd_d: FloatArray


@dataclass(frozen=True, slots=True)
class ServoSample:
    """One processed detection.

    Attributes:
        t: frame time [s]; visible: target detected; e: features (3,) (NaN if not visible);
        depth: Z [m]; qdot: joint rates the frame commands (n,) [rad/s] (0 when not servoing).
    """

    t: float
    visible: bool
    e: FloatArray
    depth: float
    qdot: FloatArray


class VisualServo:
    """IBVS and look-at on the wrist (or, coupled, on the whole arm).

    Args:
        robot: the loaded robot.
        params: IBVS gains and switches (one rate bound and one margin for both laws).
        mode: decoupled (wrist only, the paper) or coupled (7 joints, baseline).
        frame_period_s: the camera's frame period [s] (the step of the frame-hold variant).
        dt: control period [s].
        image_half: the image's half width and half height in normalised coordinates [-]
            (where ``IbvsParams.edge_gain`` is reached); None: no edge gain.

    Attributes:
        last_features: the last feature error (3,), NaN when not visible.
        samples: one :class:`ServoSample` per processed detection.
        look_error: the last look-at features (3,), NaN before any.
    """

    def __init__(
        self,
        robot: RobotModel,
        params: IbvsParams,
        mode: ArmMode = ArmMode.DECOUPLED,
        *,
        frame_period_s: float,
        dt: float,
        image_half: tuple[float, float] | None = None,
    ) -> None:
        ix = robot.index
        self._image_half = image_half
        self.params, self.mode = params, mode
        coupled = mode is ArmMode.COUPLED
        self._servo_v = as_slice(ix.arm_v if coupled else ix.wrist_v)
        self._servo_q = as_slice(ix.arm_q if coupled else ix.wrist_q)
        self._servo_idx = np.asarray(ix.arm_v if coupled else ix.wrist_v, dtype=np.intp).ravel()
        lo = robot.pin.lowerPositionLimit[self._servo_q]
        hi = robot.pin.upperPositionLimit[self._servo_q]
        limits = WristLimits(tuple(lo), tuple(hi), params.limit_margin, params.max_rate)
        self.integrator = WristReferenceIntegrator(limits, robot.q_home[self._servo_q])
        self._camera = ix.frame_camera
        n = len(robot.q_home[self._servo_q])
        self._qdot_frame, self._qdot, self._zero = np.zeros(n), np.zeros(n), np.zeros(n)
        self._L = np.zeros((3, 6))
        self._M = np.zeros((3, 6))  # L blockdiag(R_cw, R_cw), the compensation's scratch
        self._R_wc = np.zeros((3, 3))  # the camera's optical frame in the world
        self._w6, self._w6s = np.zeros(6), np.zeros(6)
        self._w3, self._w3b, self._e_dot = np.zeros(3), np.zeros(3), np.zeros(3)
        self._A = np.zeros((3, n))
        self._comp = np.zeros(n)
        # the target's own image motion: the camera-explained feature change since the last
        # frame, the last visible frame's features and time, and the filtered estimate [1/s]
        self._cam_change = np.zeros(3)
        self._e_prev = np.zeros(3)
        self._t_prev = -np.inf
        self.target_rate = np.zeros(3)
        self._target_ff = np.zeros(n)
        self._L_valid = False
        self._step_pending = False
        self._active: WristMode | None = None
        self._last_t = -np.inf
        self._frame_period, self._dt = frame_period_s, dt
        self._look_every = max(1, round(1.0 / (LOOK_RATE_HZ * dt)))
        self._look_tick = 0
        self._target = JointTarget(self.integrator.q_d, self.integrator.qdot_d)
        self._held = JointTarget(self.integrator.q_d, self._zero)
        self.last_features = np.full(3, np.nan)
        self.look_error = np.full(3, np.nan)
        self.samples: list[ServoSample] = []
        self._demand = 0.0
        # the bound in feature space needs the 3 x 3 feature Jacobian of the decoupled wrist
        self._bound_in_features = params.rate_bound is RateBound.FEATURES and n == 3
        self._weights = np.ones(3)  # the bound's row weights, set at each frame
        self._bound_work = np.zeros((9, 3))
        self._bound_free = np.zeros(3, np.intp)
        self._set_bound_weights()

    def take_demand(self) -> float:
        """The largest ratio of the servoed joints' commanded rate to their bound since the last
        call (IBVS only; a joint held at its limit in the direction it is asked to go does not
        count), and start again from 0."""
        demand, self._demand = self._demand, 0.0
        return demand

    def compute(
        self, inp: ControlInput, ref: ArmReference, detection: Detection | None
    ) -> JointTarget | None:
        """Servoed-joint targets for this tick, or None when the wrist mode is not servoed.

        Args:
            inp: this tick's state, dynamics and Horizontal Frame.
            ref: the arm reference (its ``wrist_mode`` and ``look_w``).
            detection: the latest detection delivered (processed once, when it is new).
        """
        mode = ref.wrist_mode if ref.wrist_mode in _SERVOED else None
        if mode is not self._active:
            self._enter(mode, inp)
        if detection is not None and detection.t > self._last_t:
            self._on_detection(inp, detection, servoing=mode is WristMode.IBVS)
        if mode is None:
            return None
        look = mode is WristMode.LOOK
        if look:
            self._look(inp, ref.look_w)
        hold_rate = self.params.hold_rate_between_frames or look  # LOOK always holds the rate
        self._integrate(inp, look, hold_rate)
        return self._target if hold_rate else self._held

    def in_fov_fraction(self) -> float:
        """Fraction of processed detections with the target visible (NaN before any)."""
        if not self.samples:
            return float("nan")
        return sum(s.visible for s in self.samples) / len(self.samples)

    # --- internals ---------------------------------------------------------------------------
    def _enter(self, mode: WristMode | None, inp: ControlInput) -> None:
        """A new servoed mode restarts from the measured joints, with no rate."""
        self._active = mode
        if mode is not None:
            self.integrator.reset(inp.q[self._servo_q])
            self._qdot_frame.fill(0.0)
            self._step_pending = False
            self._look_tick = 0

    def _on_detection(self, inp: ControlInput, det: Detection, servoing: bool) -> None:
        """Features and, when servoing, joint rates (eqs. 9-13) at this tick's kinematics."""
        self._last_t = det.t
        if not det.visible:  # hold; the compensation keeps the last L (dead reckoning)
            if servoing:
                self._qdot_frame.fill(0.0)
            self.last_features = np.full(3, np.nan)
            self._set_bound_weights()
            self._t_prev = -np.inf
            self.target_rate.fill(0.0)
            self._record(det, self._zero)
            return
        dyn = inp.dyn
        R_wc = dyn.frame_rotation(self._camera) @ R_MJCAM_OPT
        R_cb = dyn.base_rotation.T @ R_wc
        e = ibvs.features(det, R_cb)  # eq. 11
        ibvs.stacked_interaction_matrix(det.x, det.y, det.depth, R_cb, out=self._L)  # eq. 10
        self._L_valid = True
        self.last_features = e
        self._set_bound_weights()
        if self.params.target_motion:
            self._estimate_target_rate(e, det.t)
        if not servoing:
            self._record(det, self._zero)
            return
        J = dyn.jacobian(self._camera)[:, self._servo_v]
        self._qdot_frame[:] = self._rates(self._near_edge(e), J, R_wc)
        self._step_pending = True
        self._record(det, self._qdot_frame)

    def _near_edge(self, e: FloatArray) -> FloatArray:
        """The features the law acts on: ``e`` with its point features scaled by the edge gain,
        ``g = 1 + (edge_gain − 1) clip((u − EDGE_START) / (1 − EDGE_START), 0, 1)``, ``u`` the
        larger of ``|x|`` and ``|y|`` as a fraction of the image's half width and height; so the
        rate reaches the wrist's bound before a fast target reaches the edge (λ alone asks for
        at most λ times the half height there)."""
        k, half = self.params.edge_gain, self._image_half
        if k == 1.0 or half is None:
            return e
        u = max(abs(e[0]) / half[0], abs(e[1]) / half[1])
        g = 1.0 + (k - 1.0) * min(1.0, max(0.0, (u - EDGE_START) / (1.0 - EDGE_START)))
        out = e.copy()
        out[:2] *= g
        return out

    def _rates(self, e: FloatArray, J: FloatArray, R_wc: FloatArray) -> FloatArray:
        p = self.params
        if p.law is IbvsLaw.FEATURE_JACOBIAN:
            return ibvs.wrist_joint_rates_from_features(e, self._L, J, R_wc, p.lam, p.damping)
        xi = ibvs.camera_twist(e, self._L, p.lam, p.damping)  # eq. 12
        return ibvs.wrist_joint_rates(J, R_wc, xi, p.damping)  # eq. 13

    def _look(self, inp: ControlInput, target_w: FloatArray) -> None:
        """The look-at law, every ``LOOK_RATE_HZ`` (the rate is held in between)."""
        due = self._look_tick % self._look_every == 0
        self._look_tick += 1
        if not due:
            return
        dyn, cam, lam = inp.dyn, self._camera, self.params.lam
        if self._A.shape[1] == 3:  # decoupled: the whole law compiled
            e = np.zeros(3)
            _look_kernel(
                target_w, dyn.frame_position(cam), dyn.frame_rotation(cam), _OPT_SIGNS,
                dyn.base_rotation, dyn.jacobian(cam), self._servo_idx, lam, e, self._qdot_frame,
            )  # fmt: skip
            self.look_error = e
            return
        R_wc = dyn.frame_rotation(cam) @ R_MJCAM_OPT
        e, depth, R_cb = look_features(target_w, dyn.frame_position(cam), R_wc, dyn.base_rotation)
        L = ibvs.stacked_interaction_matrix(e[0], e[1], depth, R_cb)
        J = dyn.jacobian(cam)[:, self._servo_v]
        self._qdot_frame[:] = ibvs.wrist_joint_rates_from_features(e, L, J, R_wc, lam)
        self.look_error = e

    def _integrate(self, inp: ControlInput, look: bool, hold_rate: bool) -> None:
        """Rate hold: integrate every tick; else one frame-period step per frame, then hold."""
        if not (hold_rate or self._step_pending):
            return
        if not look and self.params.compensate_camera_motion and self._L_valid:
            np.add(self._qdot_frame, self._compensation(inp), out=self._qdot)
            if self.params.target_motion and self._A.shape[1] == 3:
                self._qdot += self._target_feed_forward(inp)
        else:
            np.copyto(self._qdot, self._qdot_frame)
        if not look:
            demand = _demand_kernel(self._qdot, self.integrator.q_d, *self.integrator.bounds)
            self._demand = max(self._demand, demand / self.params.max_rate)
            if demand > self.params.max_rate and self._bound_in_features:
                self._bounded_rate(inp)
        self.integrator.step(self._qdot, self._dt if hold_rate else self._frame_period)
        self._step_pending = False

    def _bounded_rate(self, inp: ControlInput) -> None:
        """``self._qdot`` brought within the rate bound in feature space
        (:func:`~sag_app.control.wrist_reference.bounded_rate_kernel`), on this tick's feature
        Jacobian (the compensation has just written it; without the compensation it is made)
        and the frame's row weights (:meth:`_set_bound_weights`)."""
        if not (self.params.compensate_camera_motion and self._L_valid):
            self._feature_jacobian(inp)
        bounded_rate_kernel(self._A, self._qdot, self.integrator.q_d, *self.integrator.bounds,
                            self.params.max_rate, self._weights, self.params.rate_bound_damping,
                            self._bound_work, self._bound_free, self._qdot)  # fmt: skip

    def _set_bound_weights(self) -> None:
        """The rate bound's row weights for the features of the last frame: each point row by
        the image margin its feature has left to the edge, relative to the smaller of the two
        (the feature nearer its edge keeps its motion first; floored at :data:`MARGIN_FLOOR` of
        the half image), the roll row by ``roll_weight``, rising to 1 as the roll error reaches
        :data:`ROLL_GUARD` (the roll feature is also 0 with the camera upside down, so it must
        not drift far). Without features (the target lost) the rows weigh alike but roll."""
        e, half, w = self.last_features, self._image_half, self._weights
        w[:2] = 1.0
        if half is not None and math.isfinite(e[0]):
            mx = max(half[0] - abs(e[0]), MARGIN_FLOOR * half[0])
            my = max(half[1] - abs(e[1]), MARGIN_FLOOR * half[1])
            w[0], w[1] = min(mx, my) / mx, min(mx, my) / my
        roll = abs(e[2]) if math.isfinite(e[2]) else 0.0
        base = self.params.roll_weight
        w[2] = base + (1.0 - base) * min(1.0, roll / ROLL_GUARD)

    def _compensation(self, inp: ControlInput) -> FloatArray:
        """``q̇_c = −(L J_s,c)⁺ ė_o``: cancel the feature motion ``ė_o`` of the other joints.

        With ``M = L blockdiag(R_wcᵀ, R_wcᵀ)``: ``ė_o = M (J v − J_s v_s)`` and the servo joints'
        feature Jacobian is ``M J_s``; the roll row counts rotation relative to the base.
        Preallocated buffers; the 3 × 3 least squares on floats (decoupled mode).
        """
        dyn, v, M, L = inp.dyn, inp.v, self._M, self._L
        if self._A.shape[1] == 3:  # decoupled: the whole of it compiled
            _compensation_kernel(
                dyn.jacobian(self._camera), dyn.frame_rotation(self._camera), _OPT_SIGNS, L,
                dyn.base_rotation, v, self._servo_idx, self._R_wc, M, self._A, self._w6,
                self._e_dot, self._comp,
            )  # fmt: skip
            return self._comp
        J, J_s, R_cw = self._feature_jacobian(inp)
        w6, w6s, e_dot = self._w6, self._w6s, self._e_dot
        np.matmul(J, v, out=w6)
        np.matmul(J_s, v[self._servo_v], out=w6s)
        w6 -= w6s
        np.matmul(M, w6, out=e_dot)
        np.matmul(dyn.base_rotation, v[3:6], out=self._w3)  # ω_b in the world
        np.matmul(R_cw, self._w3, out=self._w3b)
        e_dot[2] -= L[2, 3:] @ self._w3b
        A = self._A
        if A.shape[1] != 3:  # coupled: 7 joints
            out: FloatArray = -A.T @ solve3(A @ A.T, e_dot, 1e-8)
            return out
        # −Aᵀ (A Aᵀ + μ² I)⁻¹ ė_o on the nine entries of A
        _least_squares3_kernel(A, e_dot, 1e-8, self._comp)
        return self._comp

    def _estimate_target_rate(self, e: FloatArray, t: float) -> None:
        """The target's own image motion from two consecutive visible frames: their feature
        change less the change the camera's measured motion explains, over their interval;
        low-passed (:data:`TARGET_RATE_FILTER`) and bounded (:data:`TARGET_RATE_MAX`)."""
        dt = t - self._t_prev
        if dt <= TARGET_FRAMES_MAX * self._frame_period:
            for k in range(2):
                raw = (e[k] - self._e_prev[k] - self._cam_change[k]) / dt
                raw = min(TARGET_RATE_MAX, max(-TARGET_RATE_MAX, raw))
                self.target_rate[k] += (1.0 - TARGET_RATE_FILTER) * (raw - self.target_rate[k])
        else:
            self.target_rate.fill(0.0)
        self._e_prev[:] = e
        self._t_prev = t
        self._cam_change.fill(0.0)

    def _target_feed_forward(self, inp: ControlInput) -> FloatArray:
        """``−A⁻¹ [ẋ_t, ẏ_t, 0]``: the wrist rate that moves the image point with the target;
        and the camera-explained feature change of this tick, for the next estimate."""
        _target_kernel(self._A, inp.v[self._servo_v], self._e_dot, self._dt, self.target_rate,
                       self._cam_change, self._target_ff)  # fmt: skip
        return self._target_ff

    def _feature_jacobian(self, inp: ControlInput) -> tuple[FloatArray, FloatArray, FloatArray]:
        """This tick's feature Jacobian of the servoed joints, ``A = M J_s`` into ``self._A``
        (``M = L blockdiag(R_cw, R_cw)`` into ``self._M``); returns the camera Jacobian, its
        servoed columns and ``R_cw``."""
        dyn, M, L = inp.dyn, self._M, self._L
        J = dyn.jacobian(self._camera)
        # R_wc = R_wf R_MJCAM_OPT: the frame's columns with signs flipped (exact)
        np.multiply(dyn.frame_rotation(self._camera), _OPT_SIGNS, out=self._R_wc)
        R_cw = self._R_wc.T
        np.matmul(L[:, :3], R_cw, out=M[:, :3])
        np.matmul(L[:, 3:], R_cw, out=M[:, 3:])
        J_s = J[:, self._servo_v]
        np.matmul(M, J_s, out=self._A)
        return J, J_s, R_cw

    def _record(self, det: Detection, qdot: FloatArray) -> None:
        e = self.last_features.copy()
        self.samples.append(ServoSample(det.t, det.visible, e, det.depth, qdot.copy()))


@kernel
def _least_squares3_kernel(A: FloatArray, e: FloatArray, reg: float, out: FloatArray) -> None:
    """``out = −Aᵀ (A Aᵀ + reg I)⁻¹ e`` for a 3 × 3 ``A`` (the decoupled compensation), compiled
    (numba): the normal equations by :func:`solve_gram3`."""
    y0, y1, y2 = solve_gram3(A, e[0], e[1], e[2], reg)
    for k in range(3):
        out[k] = -(A[0, k] * y0 + A[1, k] * y1 + A[2, k] * y2)


@kernel
def _demand_kernel(qdot: FloatArray, q: FloatArray, lo: FloatArray, hi: FloatArray) -> float:
    """``max |q̇_k|`` over the joints not held at a limit in their rate's direction (compiled)."""
    top = 0.0
    for k in range(qdot.shape[0]):
        r = qdot[k]
        if (r > 0.0 and q[k] >= hi[k]) or (r < 0.0 and q[k] <= lo[k]):
            continue
        top = max(top, abs(r))
    return top


@kernel
def _target_kernel(
    A: FloatArray, v_s: FloatArray, e_dot_o: FloatArray, dt: float, rate: FloatArray,
    change: FloatArray, out: FloatArray,
) -> None:  # fmt: skip
    """:meth:`VisualServo._target_feed_forward`, compiled: the point features' camera-explained
    change of this tick (the other joints' ``e_dot_o`` plus the servoed joints' ``A v_s``) into
    ``change``, and ``out = −Aᵀ (A Aᵀ + reg I)⁻¹ [ẋ_t, ẏ_t, 0]``."""
    for r in range(2):
        change[r] += (e_dot_o[r] + A[r, 0] * v_s[0] + A[r, 1] * v_s[1] + A[r, 2] * v_s[2]) * dt
    y0, y1, y2 = solve_gram3(A, rate[0], rate[1], 0.0, 1e-8)
    for k in range(3):
        out[k] = -(A[0, k] * y0 + A[1, k] * y1 + A[2, k] * y2)


@kernel
def _compensation_kernel(
    J: FloatArray, R_wf: FloatArray, signs: FloatArray, L: FloatArray, R_wb: FloatArray,
    v: FloatArray, servo: NDArray[np.intp], R_wc: FloatArray, M: FloatArray, A: FloatArray,
    w6: FloatArray, e_dot: FloatArray, out: FloatArray,
) -> None:  # fmt: skip
    """:meth:`VisualServo._compensation` of the decoupled servo (three servoed joints
    ``servo``) in one compiled pass (numba): ``R_wc`` (the frame's columns times ``signs``),
    ``M = L blockdiag(R_cw, R_cw)``, ``A = M J_s``, ``ė_o = M (J v − J_s v_s)`` less the base
    rotation's share of the roll row, then ``out = −Aᵀ (A Aᵀ + μ² I)⁻¹ ė_o``
    (:func:`_least_squares3_kernel`). Every product summed in index order."""
    for r in range(3):
        for c in range(3):
            R_wc[r, c] = R_wf[r, c] * signs[c]
    for r in range(3):  # M[:, :3] = L[:, :3] R_cw, M[:, 3:] = L[:, 3:] R_cw; R_cw = R_wcᵀ
        for b in range(2):
            for c in range(3):
                M[r, 3 * b + c] = (
                    L[r, 3 * b] * R_wc[c, 0] + L[r, 3 * b + 1] * R_wc[c, 1]
                    + L[r, 3 * b + 2] * R_wc[c, 2]
                )  # fmt: skip
    for r in range(6):  # w6 = J v − J_s v_s: the twist of every other joint
        total = 0.0
        for c in range(J.shape[1]):
            total += J[r, c] * v[c]
        own = 0.0
        for k in range(servo.shape[0]):
            own += J[r, servo[k]] * v[servo[k]]
        w6[r] = total - own
    for r in range(3):
        total = 0.0
        for c in range(6):
            total += M[r, c] * w6[c]
        e_dot[r] = total
        for k in range(servo.shape[0]):
            a = 0.0
            for c in range(6):
                a += M[r, c] * J[c, servo[k]]
            A[r, k] = a
    # the roll row counts rotation relative to the base: less L[2, 3:] R_cw R_wb ω_b
    wx = R_wb[0, 0] * v[3] + R_wb[0, 1] * v[4] + R_wb[0, 2] * v[5]
    wy = R_wb[1, 0] * v[3] + R_wb[1, 1] * v[4] + R_wb[1, 2] * v[5]
    wz = R_wb[2, 0] * v[3] + R_wb[2, 1] * v[4] + R_wb[2, 2] * v[5]
    roll = 0.0
    for k in range(3):
        roll += L[2, 3 + k] * (R_wc[0, k] * wx + R_wc[1, k] * wy + R_wc[2, k] * wz)
    e_dot[2] -= roll
    _least_squares3_kernel(A, e_dot, 1e-8, out)


@kernel
def _look_kernel(
    target_w: FloatArray, p_wc: FloatArray, R_wf: FloatArray, signs: FloatArray,
    R_wb: FloatArray, J: FloatArray, servo: NDArray[np.intp], lam: float, e: FloatArray,
    qdot: FloatArray,
) -> None:  # fmt: skip
    """:meth:`VisualServo._look`'s law, compiled (numba): the look-at features
    (:func:`~sag_app.control.look_at.look_features`: ``R_wc`` the frame's columns times
    ``signs``) into ``e`` (3,), their interaction matrix (eq. 10) and the exact feature-Jacobian
    rates ``q̇ = (L blockdiag(R_wcᵀ, R_wcᵀ) J_s)⁺ (−λ e)`` of the servoed joints into ``qdot``
    (:func:`~sag_app.control.ibvs.wrist_joint_rates_from_features` without damping; the
    pseudo-inverse is LAPACK's SVD, as numpy's)."""
    R_wc = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            R_wc[r, c] = R_wf[r, c] * signs[c]
    d0, d1, d2 = target_w[0] - p_wc[0], target_w[1] - p_wc[1], target_w[2] - p_wc[2]
    pc0 = R_wc[0, 0] * d0 + R_wc[1, 0] * d1 + R_wc[2, 0] * d2  # p_c = R_wcᵀ (t − p_wc)
    pc1 = R_wc[0, 1] * d0 + R_wc[1, 1] * d1 + R_wc[2, 1] * d2
    pc2 = R_wc[0, 2] * d0 + R_wc[1, 2] * d1 + R_wc[2, 2] * d2
    # (R_cb)_2k = (R_wbᵀ R_wc)_2k = column 2 of R_wb against column k of R_wc
    rcb = np.empty(3)
    for k in range(3):
        rcb[k] = R_wb[0, 2] * R_wc[0, k] + R_wb[1, 2] * R_wc[1, k] + R_wb[2, 2] * R_wc[2, k]
    ahead = max(pc2, MIN_AHEAD_M)
    x, y = pc0 / ahead, pc1 / ahead
    scale = max(1.0, math.hypot(x, y) / MAX_OFF_AXIS)
    x, y = x / scale, y / scale
    e[0], e[1], e[2] = x, y, rcb[0]
    inv_z = 1.0 / max(ahead, MIN_DEPTH_M)
    L = np.zeros((3, 6))  # eq. 10: the point rows over the roll row
    L[0, 0], L[0, 2], L[0, 3], L[0, 4], L[0, 5] = -inv_z, x * inv_z, x * y, -(1.0 + x * x), y
    L[1, 1], L[1, 2], L[1, 3], L[1, 4], L[1, 5] = -inv_z, y * inv_z, 1.0 + y * y, -x * y, -x
    L[2, 4], L[2, 5] = -rcb[2], rcb[1]
    n = servo.shape[0]
    A = np.zeros((3, n))  # L blockdiag(R_wcᵀ, R_wcᵀ) J_s
    for k in range(n):
        j = servo[k]
        for b in range(2):
            for i in range(3):  # (R_wcᵀ J)_i = column i of R_wc against the block's rows
                cam = R_wc[0, i] * J[3 * b, j] + R_wc[1, i] * J[3 * b + 1, j]
                cam += R_wc[2, i] * J[3 * b + 2, j]
                for r in range(3):
                    A[r, k] += L[r, 3 * b + i] * cam
    pinv = np.linalg.pinv(A)
    for k in range(n):
        qdot[k] = -lam * (pinv[k, 0] * x + pinv[k, 1] * y + pinv[k, 2] * rcb[0])
