"""Arm layers on a robot whose trunk is welded to a mocap anchor (test worlds only).

The Shelbow spring (eq. 6) yields F / K_p to a static push at WR; the wrist joint impedance
(eq. 8) tracks a step and yields τ / K_p; h keeps the arm still; torques stay inside the limits.
"""

from __future__ import annotations

import dataclasses
import logging

import mujoco
import numpy as np
import pytest

from sag_app.config import build
from sag_app.control.arm import ArmController, home_arm_reference
from sag_app.control.arm_params import ArmMode, ArmParams, ShelbowParams
from sag_app.control.gripper import GripperController
from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.control.inputs import ControlInput
from sag_app.control.references import ArmReference, GripperReference, References, WristMode
from sag_app.control.shelbow import ShelbowController
from sag_app.control.whole_body import LegPostureHold, WholeBodyController
from sag_app.control.wrist import solve_reach
from sag_app.errors import ConfigError
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import ROBOT_XML, RobotModel, load_robot
from sag_app.robot.names import CMD_ARM, CMD_GRIPPER, N_COMMANDS
from sag_app.robot.state import RobotState
from sag_app.sim.loop import Handler, Simulation

log = logging.getLogger(__name__)


def welded_spec() -> mujoco.MjSpec:
    """robot.xml with the trunk welded to a mocap body at its home pose (no floor)."""
    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    spec.worldbody.add_body(name="anchor", pos=[0.0, 0.0, 0.5], mocap=True)
    weld = spec.add_equality(
        type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY, name1="anchor", name2="trunk"
    )
    weld.solref = [0.002, 1.0]
    return spec


def welded_world() -> mujoco.MjModel:
    """The compiled :func:`welded_spec`."""
    return welded_spec().compile()


@pytest.fixture(scope="module")
def world() -> tuple[mujoco.MjModel, RobotModel]:
    model = welded_world()
    return model, load_robot(model)


class PointForce(Handler):
    """A constant world force [N] at the WR point, or the EE (``at_ee``), or joint torques,
    applied every step."""

    def __init__(
        self,
        force: np.ndarray | None = None,
        joint_torque: dict[int, float] | None = None,
        at_ee: bool = False,
    ):
        self.force = np.zeros(3) if force is None else force
        self.joint_torque = joint_torque or {}
        self.at_ee = at_ee

    def before_step(self, sim: Simulation) -> None:
        ix = sim.robot.index
        sim.data.qfrc_applied[:] = 0.0
        site = ix.site_ee if self.at_ee else ix.site_wr
        body = int(sim.model.site_bodyid[site])
        point = sim.data.site_xpos[site]
        mujoco.mj_applyFT(
            sim.model, sim.data, self.force, np.zeros(3), point, body, sim.data.qfrc_applied
        )
        for dof, tau in self.joint_torque.items():
            sim.data.qfrc_applied[dof] += tau


def make_sim(
    world: tuple[mujoco.MjModel, RobotModel],
    params: ArmParams | None = None,
    handlers: list[Handler] | None = None,
) -> tuple[Simulation, WholeBodyController]:
    model, robot = world
    data = mujoco.MjData(model)
    robot.set_home(data)
    wbc = WholeBodyController(
        robot, ArmController(robot, params or ArmParams()), LegPostureHold(robot)
    )
    refs = References(arm=home_arm_reference(robot))
    return Simulation(model, data, robot, wbc, refs, handlers or []), wbc


def run(sim: Simulation, seconds: float) -> None:
    for _ in range(round(seconds / sim.dt)):
        sim.step()


def wr_position(sim: Simulation, wbc: WholeBodyController) -> np.ndarray:
    wbc.dyn.update(sim.state.q, sim.state.v)
    wbc.hf.update(wbc.dyn)
    return wbc.hf.position(sim.robot.index.frame_wr).copy()


@pytest.mark.parametrize(("axis", "force"), [(1, 5.0), (1, -5.0), (2, 5.0), (2, -5.0)])
def test_static_push_at_wr_displaces_it_by_f_over_kp(world, axis: int, force: float) -> None:
    """Eq. 6: a 5 N push along y or z of H moves WR by F / K_p = 0.1 m (within 15 %)."""
    f = np.zeros(3)
    f[axis] = force  # trunk is level and unyawed: H axes = world axes
    push = PointForce(f)
    sim, wbc = make_sim(world, handlers=[push])
    x0 = wr_position(sim, wbc)
    run(sim, 4.0)  # the light damping (ζ ≈ 0.15) leaves a slow ringing: average over [4, 6] s
    samples = []
    for _ in range(40):
        run(sim, 0.05)
        samples.append(wr_position(sim, wbc) - x0)
    dx = np.mean(samples, axis=0)
    kp = ArmParams().shelbow.kp[axis]
    log.info(
        "push %+.1f N along %s: displacement %s m (F/K_p = %.3f)",
        force,
        "xyz"[axis],
        dx,
        force / kp,
    )
    assert dx[axis] == pytest.approx(force / kp, rel=0.15)
    assert np.linalg.norm(np.delete(dx, axis)) < 0.3 * abs(force / kp)


def test_gravity_compensation_keeps_the_arm_still(world) -> None:
    sim, wbc = make_sim(world)
    x0 = wr_position(sim, wbc)
    run(sim, 1.0)
    ix = sim.robot.index
    assert np.linalg.norm(wr_position(sim, wbc) - x0) < 1e-3
    q_wr = sim.state.q[ix.arm_q[4:]]
    assert q_wr == pytest.approx(sim.refs.arm.q_wr_d, abs=1e-3)
    assert np.abs(sim.state.v[ix.arm_v]).max() < 1e-2


def test_wrist_joint_impedance_tracks_a_step_with_stiffness_kp(world) -> None:
    """Eq. 8: q_wr → q_wr_d after a step; a 0.5 N m joint torque then deflects by 0.5 / K_p."""
    sim, wbc = make_sim(world)
    ix = sim.robot.index
    q_d = sim.refs.arm.q_wr_d + np.array([0.2, -0.2, 0.3])
    sim.refs.arm = ArmReference(p_wr_h=sim.refs.arm.p_wr_h, q_wr_d=q_d)
    run(sim, 1.0)
    assert sim.state.q[ix.arm_q[4:]] == pytest.approx(q_d, abs=3e-3)
    tau = 0.5
    dofs = sim.robot.index
    mj_dofs = [int(sim.model.jnt_dofadr[sim.model.actuator_trnid[a, 0]]) for a in dofs.arm_act[4:]]
    sim.handlers.append(PointForce(joint_torque={d: tau for d in mj_dofs}))
    run(sim, 1.5)
    deflection = sim.state.q[ix.arm_q[4:]] - q_d
    log.info(
        "wrist deflection under %.1f N m: %s rad (tau/K_p = %.4f)", tau, deflection, tau / 100.0
    )
    assert deflection == pytest.approx(np.full(3, tau / ArmParams().wrist.kp), rel=0.1)


def test_arm_params_load_from_a_table_and_reject_bad_values() -> None:
    params = build(ArmParams, {"mode": "coupled", "shelbow": {"kp": [80, 50, 50]}}, "test")
    assert params.mode is ArmMode.COUPLED and params.shelbow.kp == (80.0, 50.0, 50.0)
    with pytest.raises(ConfigError, match="arm.shelbow.kd"):
        build(ArmParams, {"shelbow": {"kd": [5, -1, 5]}}, "test", "arm")
    with pytest.raises(ConfigError, match="tau_max"):
        build(ArmParams, {"wrist": {"tau_max": 20.0}}, "test", "arm")  # above the 9 N m actuator
    with pytest.raises(ConfigError, match="not one of"):
        build(ArmParams, {"ibvs": {"law": "magic"}}, "test", "arm")


def test_torques_respect_the_limits(world) -> None:
    _, robot = world
    arm = ArmController(robot, ArmParams())
    dyn = RobotDynamics(robot)
    hf = HorizontalFrame(robot.pin.nv)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = robot.q_home.copy()
        q[robot.index.arm_q] += rng.uniform(-1.0, 1.0, 7)
        v = rng.normal(scale=3.0, size=robot.pin.nv)
        dyn.update(q, v)
        hf.update(dyn)
        ref = ArmReference(p_wr_h=rng.uniform(-3, 3, 3), q_wr_d=rng.uniform(-3, 3, 3))
        state = RobotState(0.0, q, v, np.zeros(N_COMMANDS), np.zeros(4, dtype=bool))
        tau = arm.compute(ControlInput(state, dyn, hf), ref)
        assert np.all(np.abs(tau[:4]) <= 39.0) and np.all(np.abs(tau[4:]) <= 9.0)
    assert np.abs(tau).max() > 8.0  # the limits were actually reached


def test_null_space_posture_exerts_no_force_at_wr(world) -> None:
    """(J_sh⁺)ᵀ N τ_0 = 0: the posture spring is invisible at WR statically."""
    _, robot = world
    params = ShelbowParams(kp=(0.0, 0.0, 0.0), kd=(0.0, 0.0, 0.0), kp_null=50.0, kd_null=0.0)
    shelbow = ShelbowController(robot, params)
    dyn = RobotDynamics(robot)
    hf = HorizontalFrame(robot.pin.nv)
    q = robot.q_home.copy()
    q[robot.index.arm_q[:4]] += np.array([0.3, -0.2, 0.4, 0.1])  # away from the posture
    v = np.zeros(robot.pin.nv)
    dyn.update(q, v)
    hf.update(dyn)
    state = RobotState(0.0, q, v, np.zeros(N_COMMANDS), np.zeros(4, dtype=bool))
    tau = shelbow.compute(ControlInput(state, dyn, hf), ArmReference(), np.zeros(4))
    tau_posture = tau - dyn.h[robot.index.shelbow_v]
    J_sh = hf.jacobian(robot.index.frame_wr)[:3, robot.index.shelbow_v]
    assert np.linalg.norm(tau_posture) > 1.0
    # zero up to the 1e-8 m² regularisation of the projector: micro-newtons
    assert np.linalg.pinv(J_sh).T @ tau_posture == pytest.approx(np.zeros(3), abs=1e-4)


def _swivel_back(world, kd_null_singular: float) -> tuple[float, float, float]:
    """Start the Shelbow near its shoulder singularity (J2 ≈ 0), its elbow swivelled away
    from the home posture (J1 and J3 turned against each other), WR held where it is; run 3 s.
    Returns the peak |q̇| of J1-J4 while |J2| < 0.3 rad [rad/s] and J1's posture error before
    and after [rad]."""
    model, robot = world
    shelbow = dataclasses.replace(ShelbowParams(), kd_null_singular=kd_null_singular)
    sim, wbc = make_sim(world, dataclasses.replace(ArmParams(), shelbow=shelbow))
    ix = robot.index
    q0 = robot.q_home[ix.arm_q].copy()
    q = q0.copy()
    q[:4] = (-0.6, -0.13, 1.97, -1.92)  # the Approach of a placement that lost the bottle
    mj_q = [int(model.jnt_qposadr[model.actuator_trnid[a, 0]]) for a in ix.arm_act]
    sim.data.qpos[mj_q] = q
    mujoco.mj_forward(model, sim.data)
    sim.state = sim.reader.read(sim.data, sim.command)
    sim.refs.arm = ArmReference(p_wr_h=wr_position(sim, wbc), q_wr_d=q[4:].copy())
    before = abs(sim.state.q[ix.arm_q[0]] - q0[0])
    peak = 0.0
    for _ in range(round(3.0 / sim.dt)):
        sim.step()
        if abs(sim.state.q[ix.arm_q[1]]) < 0.3:  # near the singularity
            peak = max(peak, float(np.abs(sim.state.v[ix.arm_v[:4]]).max()))
    return peak, before, abs(sim.state.q[ix.arm_q[0]] - q0[0])


def test_null_space_swivel_near_the_singularity_is_slower_than_the_wrist(world) -> None:
    """Near the shoulder singularity (|J2| < 0.3 rad) the posture spring's damping rises towards
    ``kd_null_singular``: the elbow swivels back there under 1.22 rad/s (the wrist's rated
    speed), where ``kd_null`` alone swivelled it at 2 rad/s (the mechanism that lost the
    workspace sweep's seed 14); and it still goes back towards the posture."""
    p = ShelbowParams()
    fast, _, _ = _swivel_back(world, p.kd_null)  # no rise: kd_null everywhere
    slow, before, after = _swivel_back(world, p.kd_null_singular)
    log.info("Shelbow peak swivel rate: %.2f rad/s shipped, %.2f without the rise", slow, fast)
    assert fast > 1.5
    assert slow < 1.22
    assert after < before - 0.05  # it still goes back


@pytest.mark.parametrize(("j2", "same"), [(-0.7, True), (0.6, True), (-0.1, False), (0.0, False)])
def test_null_space_damping_rises_only_near_the_singularity(world, j2: float, same: bool) -> None:
    """Away from J2 = 0 (the home posture, IV-A's pushes) the spring's damping is ``kd_null``:
    the torques equal those without the rise; within ``singular_band`` they differ."""
    _, robot = world
    dyn, hf = RobotDynamics(robot), HorizontalFrame(robot.pin.nv)
    q = robot.q_home.copy()
    q[robot.index.arm_q[1]] = j2
    v = np.zeros(robot.pin.nv)
    v[robot.index.arm_v[:4]] = (0.8, -0.3, -0.8, 0.2)  # J1 and J3 turning against each other
    dyn.update(q, v)
    hf.update(dyn)
    state = RobotState(0.0, q, v, np.zeros(N_COMMANDS), np.zeros(4, dtype=bool))
    inp, ref = ControlInput(state, dyn, hf), ArmReference()
    p = ShelbowParams()
    shipped = ShelbowController(robot, p).compute(inp, ref, np.zeros(4))
    flat = dataclasses.replace(p, kd_null_singular=p.kd_null)
    without = ShelbowController(robot, flat).compute(inp, ref, np.zeros(4))
    assert bool((shipped == without).all()) is same


def test_cartesian_mode_moves_the_end_effector(world) -> None:
    """Eq. 7: the EE follows a 5 cm target offset with the wrist joints alone."""
    sim, wbc = make_sim(world)
    ix = sim.robot.index
    wbc.dyn.update(sim.state.q, sim.state.v)
    wbc.hf.update(wbc.dyn)
    p_ee = wbc.hf.position(ix.frame_ee) + np.array([0.0, 0.05, 0.0])
    sim.refs.arm = ArmReference(
        p_wr_h=sim.refs.arm.p_wr_h,
        q_wr_d=sim.refs.arm.q_wr_d,
        wrist_mode=WristMode.CARTESIAN,
        p_ee_h=p_ee,
    )
    run(sim, 1.5)
    wbc.dyn.update(sim.state.q, sim.state.v)
    wbc.hf.update(wbc.dyn)
    err = np.linalg.norm(wbc.hf.position(ix.frame_ee) - p_ee)
    assert err < 0.02  # soft Shelbow and a rank-2 J_wr: a cm-level tracking error


def test_reach_solution_meets_the_grasp_pose(world) -> None:
    _, robot = world
    dyn = RobotDynamics(robot)
    hf = HorizontalFrame(robot.pin.nv)
    hf.update(dyn)
    ix = robot.index
    p_wr, p_ee = hf.position(ix.frame_wr), hf.position(ix.frame_ee)
    # a feasible pose keeps |EE - WR| (J6's axis passes through WR, the EE lies on J7's axis)
    p_wr_d = p_wr + [0.1, 0.05, -0.15]
    pitch = np.radians(-25.0)
    p_ee_d = p_wr_d + np.linalg.norm(p_ee - p_wr) * np.array([np.cos(pitch), 0.0, np.sin(pitch)])
    ref = ArmReference(p_wr_h=p_wr_d, p_ee_h=p_ee_d)
    q_arm = solve_reach(robot, robot.q_home, hf, ref, robot.pin.createData())
    q = robot.q_home.copy()
    q[ix.arm_q] = q_arm
    dyn.update(q, np.zeros(robot.pin.nv))
    hf.update(dyn)
    assert hf.position(ix.frame_wr) == pytest.approx(ref.p_wr_h, abs=1e-4)
    assert hf.position(ix.frame_ee) == pytest.approx(ref.p_ee_h, abs=1e-4)
    assert abs(hf.rotation(ix.frame_ee)[2, 1]) < 1e-4  # finger axis horizontal


def test_reach_mode_brings_the_end_effector_to_the_grasp_pose(world) -> None:
    """REACH: WR and the arm joints along a smooth path to the once-solved pose (open loop)."""
    sim, wbc = make_sim(world)
    ix = sim.robot.index
    p_wr = sim.refs.arm.p_wr_h + np.array([0.1, 0.05, -0.15])
    pitch = np.radians(-25.0)
    p_ee = p_wr + 0.2886 * np.array([np.cos(pitch), 0.0, np.sin(pitch)])  # |EE - WR| at home
    sim.refs.arm = ArmReference(p_wr_h=p_wr, p_ee_h=p_ee, wrist_mode=WristMode.REACH)
    run(sim, 0.5)
    motion = wbc.arm.wrist.reach
    assert motion is not None
    run(sim, 2.5)
    assert wbc.arm.wrist.reach is motion  # solved once
    wbc.dyn.update(sim.state.q, sim.state.v)
    wbc.hf.update(wbc.dyn)
    err = np.linalg.norm(wbc.hf.position(ix.frame_ee) - p_ee)
    log.info("reach: EE error %.4f m, 1.5 s after the end of the 1.5 s reach", err)
    assert err < 0.02  # the soft, lightly damped Shelbow still rings a little


@pytest.mark.parametrize(("rate", "still"), [(0.3, True), (None, False)])
def test_after_a_reach_the_held_arm_keeps_its_posture(
    world, rate: float | None, still: bool
) -> None:
    """A reach down and to the side leaves J1-J4 up to 2.4 rad from the home posture. The
    wrist then held where it is (HOLD, the recovery after a miss): with the reach's posture
    held the end-effector stays within 1 cm for 1.5 s; stepped back to the home posture at
    once (``posture_return_rate = None``), the posture spring swivels the arm and the hand
    swings by decimetres (0.52 m, measured). Back in a servoed mode the posture walks home at
    the return rate."""
    params = ArmParams(shelbow=ShelbowParams(posture_return_rate=rate))
    sim, wbc = make_sim(world, params)
    ix = sim.robot.index
    p_wr = sim.refs.arm.p_wr_h + np.array([0.15, 0.15, -0.35])
    pitch = np.radians(-60.0)
    p_ee = p_wr + 0.2886 * np.array([np.cos(pitch), 0.0, np.sin(pitch)])
    sim.refs.arm = ArmReference(p_wr_h=p_wr, p_ee_h=p_ee, wrist_mode=WristMode.REACH)
    run(sim, 3.0)
    wr0, ee0 = wr_position(sim, wbc), wbc.hf.position(ix.frame_ee).copy()
    q_wr = sim.state.q[ix.wrist_q].copy()
    sim.refs.arm = ArmReference(p_wr_h=wr0, p_ee_h=ee0, wrist_mode=WristMode.HOLD, q_wr_d=q_wr)
    worst = 0.0
    for _ in range(150):
        run(sim, 0.01)
        wr_position(sim, wbc)
        worst = max(worst, float(np.linalg.norm(wbc.hf.position(ix.frame_ee) - ee0)))
    assert (worst < 0.01) if still else (worst > 0.1)
    if rate is not None:  # servoing again: the posture walks back to the home one
        held = wbc.arm._posture.copy()
        sim.refs.arm = dataclasses.replace(sim.refs.arm, wrist_mode=WristMode.IBVS)
        run(sim, 1.0)
        moved = np.abs(wbc.arm._posture - held)
        assert np.all(moved <= rate * 1.0 + 1e-6) and moved.max() > 0.9 * rate


def test_gripper_targets_are_half_the_opening(world) -> None:
    _, robot = world
    gripper = GripperController(robot)
    out = np.zeros(2)
    assert gripper.compute(GripperReference(0.06), out) == pytest.approx([0.03, 0.03])
    assert gripper.compute(GripperReference(0.0), out) == pytest.approx([0.0, 0.0])
    assert gripper.compute(GripperReference(0.5), out) == pytest.approx([0.0425, 0.0425])


def test_gripper_closes_on_a_box_with_the_force_limit() -> None:
    """Closing (opening = 0) on a 6 cm box: it stays between the pads, squeezed at ≤ 40 N."""
    spec = welded_spec()
    probe = spec.compile()
    probe_robot = load_robot(probe)
    probe_data = mujoco.MjData(probe)
    probe_robot.set_home(probe_data)
    p_ee = probe_data.site_xpos[probe_robot.index.site_ee].copy()
    box = spec.worldbody.add_body(name="box", pos=list(p_ee))  # gripper y = world -y at home
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.03, 0.02], mass=0.3)
    model = spec.compile()
    robot = load_robot(model)
    sim, _ = make_sim((model, robot))
    ix = robot.index
    fingers = [int(model.jnt_qposadr[model.actuator_trnid[a, 0]]) for a in ix.gripper_act]
    sim.data.qpos[fingers] = 0.031  # start just outside the box
    mujoco.mj_forward(model, sim.data)
    sim.refs.gripper = GripperReference(0.0)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "box")
    peak = 0.0
    for _ in range(1000):
        sim.step()
        peak = max(peak, float(np.abs(sim.data.actuator_force[ix.gripper_act]).max()))
    offset = sim.data.xpos[body] - sim.data.site_xpos[ix.site_ee]
    opening = float(sim.state.q[ix.finger_q].sum())
    assert np.linalg.norm(offset) < 0.02  # held (the soft arm sags with the unmodelled 0.3 kg)
    assert opening == pytest.approx(0.06, abs=2e-3)  # stopped by the box, not closed
    assert 35.0 < peak <= 40.0 + 1e-9


def test_whole_body_command_layout_and_coupled_hold(world) -> None:
    """The command vector follows names.CMD_*; coupled mode holds the initial joints stiffly."""
    sim, wbc = make_sim(
        world, ArmParams(mode=ArmMode.COUPLED), [PointForce(np.array([0.0, 5.0, 0.0]))]
    )
    x0 = wr_position(sim, wbc)
    run(sim, 1.0)
    cmd = sim.command
    assert cmd.shape == (N_COMMANDS,)
    assert cmd[list(CMD_GRIPPER)] == pytest.approx([0.0425, 0.0425])
    assert cmd[list(CMD_ARM)] == pytest.approx(wbc.arm.tau)
    dy = wr_position(sim, wbc)[1] - x0[1]
    log.info("coupled: a 5 N push moves WR by %.4f m", dy)
    assert abs(dy) < 0.02  # stiff: far less than the 0.1 m of the decoupled spring
    log.info("whole-body controller cost: %.1f us/tick", 1e6 * wbc.cost_total_s / wbc.n_ticks)


def test_home_reference_is_the_home_pose(world) -> None:
    _, robot = world
    ref = home_arm_reference(robot)
    dyn = RobotDynamics(robot)
    hf = HorizontalFrame(robot.pin.nv)
    hf.update(dyn)
    assert ref.p_wr_h == pytest.approx(hf.position(robot.index.frame_wr))
    assert ref.p_ee_h == pytest.approx(hf.position(robot.index.frame_ee))
    assert ref.wrist_mode is WristMode.HOLD


def test_payload_feed_forward_is_mujocos_force_at_the_ee(world) -> None:
    """``f_ee_h`` adds ``J_eeᵀ f`` on the seven arm joints: pinocchio's torques equal the
    generalized force MuJoCo's mj_applyFT makes of the same force at the EE site."""
    model, robot = world
    ix = robot.index
    sim, wbc = make_sim(world)
    arm_qpos = ix.joint_qpos[np.asarray(ix.arm_q) - 7]
    arm_dof = ix.joint_qvel[np.asarray(ix.arm_v) - 6]
    rng = np.random.default_rng(3)
    f = np.array([0.4, -0.3, 5.1])  # H = world: the welded trunk is level and unyawed
    for _ in range(5):
        robot.set_home(sim.data)
        sim.data.qpos[arm_qpos] += rng.uniform(-0.4, 0.4, 7)
        mujoco.mj_forward(model, sim.data)
        state = sim.reader.read(sim.data, sim.command)
        wbc.dyn.update(state.q, state.v)
        wbc.hf.update(wbc.dyn)
        inp = ControlInput(state, wbc.dyn, wbc.hf)
        ref = ArmReference(  # springs at rest: no torque limit reached
            p_wr_h=wbc.hf.position(ix.frame_wr).copy(), q_wr_d=state.q[ix.wrist_q].copy()
        )
        bare = wbc.arm.compute(inp, ref).copy()
        loaded = wbc.arm.compute(inp, dataclasses.replace(ref, f_ee_h=f)).copy()
        qfrc = np.zeros(model.nv)
        body = int(model.site_bodyid[ix.site_ee])
        point = sim.data.site_xpos[ix.site_ee]
        mujoco.mj_applyFT(model, sim.data, f, np.zeros(3), point, body, qfrc)
        assert loaded - bare == pytest.approx(qfrc[arm_dof], abs=1e-9)


def test_payload_feed_forward_holds_the_hand_where_it_was(world) -> None:
    """A 0.52 kg weight hung at the EE: fed forward there, the hand stays within 5 mm; without,
    the soft Shelbow lets it sink several centimetres."""
    weight = np.array([0.0, 0.0, -9.81 * 0.52])
    sinks = {}
    for fed in (False, True):
        sim, wbc = make_sim(world, handlers=[PointForce(weight, at_ee=True)])
        if fed:
            sim.refs.arm = dataclasses.replace(sim.refs.arm, f_ee_h=-weight)
        ix = sim.robot.index
        mujoco.mj_forward(sim.model, sim.data)
        p0 = sim.data.site_xpos[ix.site_ee].copy()
        run(sim, 4.0)
        sinks[fed] = float(np.linalg.norm(sim.data.site_xpos[ix.site_ee] - p0))
    log.info("EE displaced by a 0.52 kg load: %.4f m without, %.4f m with", *sinks.values())
    assert sinks[True] < 0.005
    assert sinks[False] > 0.03


def test_a_reach_motion_aims_at_the_goals_it_was_solved_for_only() -> None:
    """The wrist's REACH solves a new path when the reach writes new goals (a stand-off, then
    the grasp pose): the motion knows the goals it was solved for."""
    from sag_app.control.wrist import ReachMotion

    wr, ee = np.array([0.5, 0.1, 0.6]), np.array([0.7, 0.1, 0.55])
    motion = ReachMotion(np.zeros(7), np.ones(7), 1.5, 0.001, np.concatenate((wr, ee)))
    assert motion.aims_at(wr.copy(), ee.copy())
    assert not motion.aims_at(wr, ee + np.array([0.0, 0.0, 1e-9]))
    assert not ReachMotion(np.zeros(7), np.ones(7), 1.5, 0.001).aims_at(wr, ee)
