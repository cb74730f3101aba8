"""Closed-loop IBVS on a standing robot (legs held by LegPostureHold), rendered camera at 30 Hz.

The blue bottle stands on a stool ≈ 1 m ahead of the camera and 0.15 m to the left, so it
starts off-centre (‖(x, y)‖ ≈ 0.21). The feature error must decay roughly exponentially at a
rate near λ = 3 and converge to ‖(x, y)‖ < 0.02, with the detections delivered one frame late
(the camera's default latency). The servo is a layer of the whole-body controller: it reads the
camera handler's published detections, never ``MjData``.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from sag_app.control.arm import ArmController, home_arm_reference
from sag_app.control.arm_params import ArmMode, ArmParams, IbvsLaw, IbvsParams
from sag_app.control.fastmath import solve3
from sag_app.control.references import References, WristMode
from sag_app.control.visual_servo import VisualServo
from sag_app.control.whole_body import LegPostureHold, WholeBodyController
from sag_app.robot.model import RobotModel, load_robot
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Simulation
from sag_app.sim.params import (
    BottleParams,
    CameraParams,
    StoolParams,
    VisionWorkerKind,
    WorldParams,
)
from sag_app.sim.world import build_world

log = logging.getLogger(__name__)

LAM = 3.0


def world(bottle: bool = True) -> tuple[mujoco.MjModel, RobotModel]:
    xy = (1.6, 0.15)
    params = WorldParams(
        bottle=BottleParams(enabled=bottle, pos=(*xy, 0.0)),
        stool=StoolParams(pos=xy, height=0.55),
    )
    model = build_world(params, 0.001)
    return model, load_robot(model)


@pytest.fixture(scope="module")
def scene() -> tuple[mujoco.MjModel, RobotModel]:
    return world()


def make_sim(
    scene: tuple[mujoco.MjModel, RobotModel],
    params: ArmParams,
    mode: WristMode = WristMode.IBVS,
    camera_params: CameraParams | None = None,
) -> tuple[Simulation, VisualServo, CameraSensor]:
    model, robot = scene
    data = mujoco.MjData(model)
    robot.set_home(data)
    arm = ArmController(robot, params)
    cam = camera_params or CameraParams(width=320, height=240, worker=VisionWorkerKind.INLINE)
    camera = CameraSensor(cam)
    servo = VisualServo(robot, params.ibvs, params.mode, frame_period_s=camera.period_s, dt=0.001)
    wbc = WholeBodyController(robot, arm, LegPostureHold(robot), servo=servo, detections=camera)
    refs = References(arm=replace(home_arm_reference(robot), wrist_mode=mode))
    return Simulation(model, data, robot, wbc, refs, [camera]), servo, camera


def run(sim: Simulation, seconds: float) -> None:
    sim.open()
    try:
        for _ in range(round(seconds / sim.dt)):
            sim.step()
    finally:
        sim.close()


def decay_rate(servo: VisualServo, floor: float = 0.03) -> tuple[float, float]:
    """Fit log‖(x, y)‖ over [0.1 s, first time below ``floor``]: (rate [1/s], e0)."""
    t = np.array([s.t for s in servo.samples])
    n = np.linalg.norm(np.array([s.e[:2] for s in servo.samples]), axis=1)
    end = int(np.argmax(n < floor))
    sel = slice(int(np.searchsorted(t, 0.1)), end)
    slope = np.polyfit(t[sel], np.log(n[sel]), 1)[0]
    return -float(slope), float(n[0])


CASES = {
    "paper": ArmParams(),
    "paper+compensation": ArmParams(ibvs=IbvsParams(compensate_camera_motion=True)),
    "feature_jacobian": ArmParams(ibvs=IbvsParams(law=IbvsLaw.FEATURE_JACOBIAN)),
    "coupled": ArmParams(mode=ArmMode.COUPLED),
    "hold_reference_between_frames": ArmParams(
        ibvs=IbvsParams(hold_rate_between_frames=False, target_motion=False)
    ),
    "target_motion": ArmParams(
        ibvs=IbvsParams(
            law=IbvsLaw.FEATURE_JACOBIAN, compensate_camera_motion=True, target_motion=True
        )
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_features_decay_near_lambda_and_converge(scene, case: str) -> None:
    sim, servo, _ = make_sim(scene, CASES[case])
    run(sim, 2.5)
    assert all(s.visible for s in servo.samples)
    rate, e0 = decay_rate(servo)
    t = np.array([s.t for s in servo.samples])
    n = np.linalg.norm(np.array([s.e[:2] for s in servo.samples]), axis=1)
    tail = n[t > 2.0]
    log.info(
        "%s: e0 %.3f, decay rate %.2f 1/s (λ = %.1f), ‖e‖ after 2 s <= %.4f",
        case,
        e0,
        rate,
        LAM,
        tail.max(),
    )
    assert e0 > 0.15  # really started off-centre
    assert 0.6 * LAM < rate < 1.4 * LAM
    assert tail.max() < 0.02
    if CASES[case].ibvs.target_motion:  # the bottle stands still: its own motion is ~0
        assert np.abs(servo.target_rate[:2]).max() < 0.05


def test_lost_target_holds_the_reference() -> None:
    """No blob: not visible, zero rate, the wrist target stays where the servo started."""
    sim, servo, _ = make_sim(world(bottle=False), ArmParams())
    ix = sim.robot.index
    q0 = sim.state.q[ix.wrist_q].copy()
    run(sim, 0.2)
    assert servo.samples and not any(s.visible for s in servo.samples)
    assert servo.in_fov_fraction() == 0.0
    assert np.all(np.isnan(servo.last_features))
    assert servo.integrator.q_d == pytest.approx(q0, abs=1e-3)
    assert servo.integrator.qdot_d == pytest.approx(np.zeros(3))


def test_servo_is_deterministic_and_the_process_worker_gives_the_inline_results(scene) -> None:
    results = []
    for worker in (VisionWorkerKind.INLINE, VisionWorkerKind.INLINE, VisionWorkerKind.PROCESS):
        cam = CameraParams(width=320, height=240, worker=worker)
        sim, servo, _ = make_sim(scene, ArmParams(), camera_params=cam)
        run(sim, 0.3)
        results.append((np.array([s.e for s in servo.samples]), sim.data.qpos.copy()))
    for e, qpos in results[1:]:
        assert np.array_equal(results[0][0], e)
        assert np.array_equal(results[0][1], qpos)


def test_detections_arrive_one_frame_late(scene) -> None:
    """Frame k (rendered at t_k) reaches the controller at t_k + one frame period."""
    sim, servo, camera = make_sim(scene, ArmParams())
    sim.open()
    try:
        published = []
        for _ in range(120):
            sim.step()
            det = camera.latest_detection
            if det is not None and (not published or published[-1][1] != det.t):
                published.append((sim.time, det.t))
    finally:
        sim.close()
    assert [round(t, 3) for t, _ in published] == [0.066, 0.099]
    assert [round(t, 3) for _, t in published] == [0.033, 0.066]


def test_hold_mode_detects_but_does_not_servo(scene) -> None:
    """Outside IBVS and LOOK the layer returns no target (eq. 8 holds q_wr_d) yet still
    processes every detection; entering IBVS restarts from the measured joints."""
    sim, servo, _ = make_sim(scene, ArmParams(), mode=WristMode.HOLD)
    run(sim, 0.2)
    assert servo.samples and all(s.visible for s in servo.samples)
    assert all(not s.qdot.any() for s in servo.samples)  # nothing commanded
    q_home = sim.robot.q_home[sim.robot.index.wrist_q]
    assert sim.state.q[sim.robot.index.wrist_q] == pytest.approx(q_home, abs=0.02)


def test_look_mode_points_the_camera_at_a_world_point(scene) -> None:
    """LOOK: the look-at law turns the camera to a point 40° to the left, upright (the error
    starts at the 0.8 bound; afterwards the soft Shelbow's sway stays in it, a few 0.01)."""
    sim, servo, _ = make_sim(world(bottle=False), ArmParams(), mode=WristMode.LOOK)
    sim.refs.arm = replace(sim.refs.arm, look_w=np.array([1.5, 1.3, 0.5]))
    errors = []
    sim.open()
    try:
        for _ in range(3000):
            sim.step()
            errors.append(servo.look_error.copy())
    finally:
        sim.close()
    e = np.array(errors)
    assert np.linalg.norm(e[20, :2]) > 0.7  # far off at the start
    late = e[1500:]
    assert np.linalg.norm(late[:, :2], axis=1).max() < 0.08
    assert np.abs(late[:, 2]).max() < 0.05  # the roll feature (camera upright)
    assert np.linalg.norm(late[:, :2], axis=1).mean() < 0.05


def test_solve3_matches_lapack() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        X = rng.normal(size=(3, 3))
        A, b = X @ X.T + 0.1 * np.eye(3), rng.normal(size=3)
        expected = np.linalg.solve(A + 1e-8 * np.eye(3), b)
        assert solve3(A, b, 1e-8) == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_the_edge_gain_raises_the_point_gain_only_near_the_image_edge(scene) -> None:
    """``edge_gain`` 3: the point features count once in the image's middle half, three times
    at its edge (the roll feature always once); 1 (the default) or no image size: unchanged."""
    _, robot = scene
    half = (0.52, 0.39)
    params = replace(IbvsParams(), edge_gain=3.0)
    servo = VisualServo(robot, params, frame_period_s=1 / 30, dt=0.001, image_half=half)
    centre, edge = np.array([0.1, -0.15, 0.2]), np.array([0.2, -0.39, 0.2])
    assert np.array_equal(servo._near_edge(centre), centre)
    assert servo._near_edge(edge) == pytest.approx([0.6, -1.17, 0.2])
    halfway = np.array([0.39, 0.0, 0.0])  # 0.75 of the half width: half-way up the ramp
    assert servo._near_edge(halfway)[0] == pytest.approx(2.0 * 0.39)
    for plain in (VisualServo(robot, IbvsParams(), frame_period_s=1 / 30, dt=0.001,
                              image_half=half),
                  VisualServo(robot, params, frame_period_s=1 / 30, dt=0.001)):  # fmt: skip
        assert plain._near_edge(edge) is edge
