"""Closed-loop IBVS on a standing robot (legs held by LegPostureHold), rendered camera at 30 Hz.

The blue bottle stands on a stool ≈ 1 m ahead of the camera and 0.15 m to the left, so it
starts off-centre (‖(x, y)‖ ≈ 0.21). The feature error must decay roughly exponentially at a
rate near λ = 3 and converge to ‖(x, y)‖ < 0.02.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np
import pytest

from sag_app.control.arm import ArmController, home_arm_reference
from sag_app.control.arm_params import ArmMode, ArmParams, IbvsLaw, IbvsParams
from sag_app.control.references import References, WristMode
from sag_app.control.visual_servo import VisualServo
from sag_app.control.whole_body import LegPostureHold, WholeBodyController
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import RobotModel, load_robot
from sag_app.scenario import BottleParams, CameraParams, StoolParams, WorldParams
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Simulation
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
    scene: tuple[mujoco.MjModel, RobotModel], params: ArmParams
) -> tuple[Simulation, VisualServo]:
    model, robot = scene
    data = mujoco.MjData(model)
    robot.set_home(data)
    arm = ArmController(robot, params)
    wbc = WholeBodyController(robot, arm, LegPostureHold(robot))
    refs = References(arm=home_arm_reference(robot))
    camera = CameraSensor(CameraParams(width=320, height=240))
    servo = VisualServo(robot, params.ibvs, camera, params.mode, arm.joint_target, dynamics=wbc.dyn)
    return Simulation(model, data, robot, wbc, refs, [camera, servo]), servo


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
    "hold_reference_between_frames": ArmParams(ibvs=IbvsParams(hold_rate_between_frames=False)),
}


@pytest.mark.parametrize("case", list(CASES))
def test_features_decay_near_lambda_and_converge(scene, case: str) -> None:
    sim, servo = make_sim(scene, CASES[case])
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
    if CASES[case].mode is ArmMode.DECOUPLED:
        assert sim.refs.arm.wrist_mode is WristMode.IBVS


def test_lost_target_holds_the_reference() -> None:
    """No blob: not visible, zero rate, q_wr_d stays where the servo started."""
    sim, servo = make_sim(world(bottle=False), ArmParams())
    ix = sim.robot.index
    q0 = sim.state.q[ix.arm_q[4:]].copy()
    run(sim, 0.2)
    assert servo.samples and not any(s.visible for s in servo.samples)
    assert servo.in_fov_fraction() == 0.0
    assert np.all(np.isnan(servo.last_features))
    assert sim.refs.arm.q_wr_d == pytest.approx(q0, abs=1e-3)
    assert sim.refs.arm.qd_wr_d == pytest.approx(np.zeros(3))


def test_servo_is_deterministic_in_lockstep(scene) -> None:
    results = []
    for _ in range(2):
        sim, servo = make_sim(scene, ArmParams())
        run(sim, 0.3)
        results.append((np.array([s.e for s in servo.samples]), sim.data.qpos.copy()))
    assert np.array_equal(results[0][0], results[1][0])
    assert np.array_equal(results[0][1], results[1][1])


def test_compensation_with_shared_or_own_kinematics_agree(scene) -> None:
    """The 1 kHz compensation gives the same rates from the controller's terms or its own."""
    sim, servo = make_sim(scene, ArmParams(ibvs=IbvsParams(compensate_camera_motion=True)))
    run(sim, 0.2)
    sim.state = sim.reader.read(sim.data, sim.command)  # both paths at the same state
    assert isinstance(sim.controller, WholeBodyController)
    sim.controller.dyn.update(sim.state.q, sim.state.v)
    shared = servo._compensation(sim).copy()
    servo.dynamics = RobotDynamics(sim.robot)  # kinematics of its own, at the same state
    servo.dynamics.update(sim.state.q, sim.state.v)
    own = servo._compensation(sim)
    assert np.linalg.norm(shared) > 1e-4  # the robot moves: something to compensate
    assert own == pytest.approx(shared, rel=1e-9, abs=1e-12)


def test_inactive_servo_detects_but_leaves_the_references(scene) -> None:
    sim, servo = make_sim(scene, ArmParams())
    servo.deactivate()
    before = sim.refs.arm
    run(sim, 0.1)
    assert servo.samples and servo.last_detection is not None and servo.last_detection.visible
    assert sim.refs.arm is before  # untouched
    servo.activate()
    sim.step()
    assert sim.refs.arm.wrist_mode is WristMode.IBVS
