"""The robot model and its loader: mass, names, home pose, camera, Jacobian vs finite diff."""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sag_app.errors import ModelError
from sag_app.robot import names
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.index import resolve_index
from sag_app.robot.model import ROBOT_XML, SCENE_XML, RobotModel, load_robot

FOOT_RADIUS = 0.032  # [m]
EXPECTED_ACTUATORS = [
    *(names.leg_joint(leg, j) for leg in names.LEGS for j in names.LEG_JOINTS),
    *names.ARM_JOINTS,
    *names.GRIPPER_ACTUATORS,
]


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return load_robot()


def test_total_mass_matches_the_paper(robot: RobotModel) -> None:
    assert 135.0 <= robot.mass <= 145.0  # paper: 140 kg with the arm


def test_scene_and_robot_paths_exist() -> None:
    assert ROBOT_XML.is_file() and SCENE_XML.is_file()
    assert ROBOT_XML.parent == SCENE_XML.parent


def test_robot_file_is_self_contained_for_pinocchio() -> None:
    """pinocchio's MJCF parser: no <include>, no <frame>, every body with an <inertial>."""
    root = ElementTree.parse(ROBOT_XML).getroot()
    assert root.find(".//include") is None and root.find(".//frame") is None
    bodies = root.findall(".//worldbody//body")
    assert len(bodies) > 20
    assert all(body.find("inertial") is not None for body in bodies)


def test_actuators_in_the_contract_order(robot: RobotModel) -> None:
    ix = robot.index
    got = [robot.mj.actuator(int(a)).name for a in ix.actuators]
    assert got == EXPECTED_ACTUATORS
    alone = load_robot(mujoco.MjModel.from_xml_path(str(ROBOT_XML)))
    assert alone.index.actuators.tolist() == list(range(len(EXPECTED_ACTUATORS)))
    assert np.array_equal(ix.leg_act.ravel(), ix.actuators[:12])
    assert np.array_equal(ix.arm_act, ix.actuators[12:19])
    assert np.array_equal(ix.gripper_act, ix.actuators[19:])


def test_pinocchio_indices_name_the_right_joints(robot: RobotModel) -> None:
    ix, model = robot.index, robot.pin
    v_name = {model.joints[j].idx_v: model.names[j] for j in range(2, model.njoints)}
    q_name = {model.joints[j].idx_q: model.names[j] for j in range(2, model.njoints)}
    for leg, (v_row, q_row) in zip(names.LEGS, zip(ix.leg_v, ix.leg_q, strict=True), strict=True):
        expected = [names.leg_joint(leg, j) for j in names.LEG_JOINTS]
        assert [v_name[int(i)] for i in v_row] == expected
        assert [q_name[int(i)] for i in q_row] == expected
    assert [v_name[int(i)] for i in ix.arm_v] == list(names.ARM_JOINTS)
    assert [v_name[int(i)] for i in ix.shelbow_v] == list(names.SHELBOW_JOINTS)
    assert [v_name[int(i)] for i in ix.wrist_v] == list(names.WRIST_JOINTS)
    assert [q_name[int(i)] for i in ix.shelbow_q] == list(names.SHELBOW_JOINTS)
    assert [q_name[int(i)] for i in ix.wrist_q] == list(names.WRIST_JOINTS)
    assert [q_name[int(i)] for i in ix.finger_q] == list(names.FINGER_JOINTS)
    assert model.frames[ix.frame_wr].name == names.SITE_WR
    assert [model.frames[int(f)].name for f in ix.frame_feet] == [
        names.foot_site(leg) for leg in names.LEGS
    ]


def test_mujoco_ids_name_the_right_objects(robot: RobotModel) -> None:
    ix, m = robot.index, robot.mj
    assert m.body(ix.trunk_body).name == names.TRUNK_BODY
    assert m.body(ix.forearm_body).name == names.FOREARM_BODY
    assert [m.geom(int(g)).name for g in ix.foot_geoms] == [
        names.foot_geom(leg) for leg in names.LEGS
    ]
    assert [m.geom(int(g)).name for g in ix.pad_geoms] == list(names.FINGER_PAD_GEOMS)
    assert m.site(ix.site_camera).name == names.SITE_CAMERA
    assert m.cam(ix.camera).name == names.CAMERA
    assert ix.arm_v.flags.writeable is False


def test_missing_mujoco_name_lists_valid_names() -> None:
    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    spec.site(names.SITE_WR).name = "wrist_point"
    with pytest.raises(ModelError, match="'wr'") as err:
        load_robot(spec.compile())
    assert "wrist_point" in str(err.value) and "valid names" in str(err.value)


def test_missing_pinocchio_frame_lists_valid_names(tmp_path: Path) -> None:
    text = ROBOT_XML.read_text().replace('<site name="ee"', '<site name="tcp"')
    bad = tmp_path / "robot.xml"
    bad.write_text(text)
    with pytest.raises(ModelError, match="'ee'") as err:
        resolve_index(
            mujoco.MjModel.from_xml_path(str(ROBOT_XML)), pin.buildModelFromMJCF(str(bad))
        )
    assert "tcp" in str(err.value)


def _standing_height(robot: RobotModel) -> float:
    """Base height with the feet on the floor at the home joint angles, from FK [m]."""
    dyn = RobotDynamics(robot)
    feet_z = [dyn.frame_position(int(f))[2] for f in robot.index.frame_feet]
    return float(robot.q_home[2] - np.mean(feet_z) + FOOT_RADIUS)


def test_home_keyframe_matches_set_home(robot: RobotModel) -> None:
    data_key = mujoco.MjData(robot.mj)
    mujoco.mj_resetDataKeyframe(robot.mj, data_key, robot.mj.key("home").id)
    data = mujoco.MjData(robot.mj)
    robot.set_home(data)
    np.testing.assert_allclose(data.qpos, data_key.qpos, atol=1e-12)
    np.testing.assert_allclose(robot.home_qpos(), data_key.qpos, atol=1e-12)
    np.testing.assert_allclose(data.ctrl, data_key.ctrl, atol=1e-12)


def test_home_pose_holds_with_joint_pd(robot: RobotModel) -> None:
    m, ix = robot.mj, robot.index
    data = mujoco.MjData(m)
    robot.set_home(data)
    acts = np.concatenate([ix.leg_act.ravel(), ix.arm_act])
    qadr = ix.joint_qpos[np.concatenate([ix.leg_q.ravel(), ix.arm_q]) - 7]
    vadr = ix.joint_qvel[np.concatenate([ix.leg_v.ravel(), ix.arm_v]) - 6]
    q_ref = data.qpos[qadr].copy()
    kp = np.r_[np.full(12, 3000.0), np.full(4, 300.0), np.full(3, 50.0)]  # [N m/rad]
    kd = np.r_[np.full(12, 100.0), np.full(4, 20.0), np.full(3, 2.0)]  # [N m s/rad]
    for _ in range(round(1.0 / m.opt.timestep)):
        data.ctrl[acts] = kp * (q_ref - data.qpos[qadr]) - kd * data.qvel[vadr]
        mujoco.mj_step(m, data)
    q, v = robot.mj_to_pin(data.qpos, data.qvel)
    assert q[2] == pytest.approx(_standing_height(robot), abs=0.03)
    assert np.linalg.norm(q[3:5]) < 0.02  # roll/pitch stay small (quat x, y)
    assert np.abs(v).max() < 0.05
    touching = {int(g) for c in data.contact[: data.ncon] for g in (c.geom1, c.geom2)}
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert touching - {floor} == set(ix.foot_geoms.tolist())


def test_standing_height_is_hr2_value(robot: RobotModel) -> None:
    assert _standing_height(robot) == pytest.approx(0.494, abs=0.002)  # facts sheet 1.6


def test_camera_at_home_looks_ahead_and_sees_past_the_fingers(robot: RobotModel) -> None:
    data = mujoco.MjData(robot.mj)
    robot.set_home(data)
    ix = robot.index
    np.testing.assert_allclose(data.site_xpos[ix.site_camera], data.cam_xpos[ix.camera], atol=1e-12)
    np.testing.assert_allclose(data.site_xmat[ix.site_camera], data.cam_xmat[ix.camera], atol=1e-12)
    r_wc = data.cam_xmat[ix.camera].reshape(3, 3)
    look, up = -r_wc[:, 2], r_wc[:, 1]
    pitch = np.degrees(np.arctan2(look[2], look[0]))
    assert abs(look[1]) < 1e-3 and -45.0 < pitch < -30.0  # straight ahead, looking down
    assert abs(up[1]) < 1e-3 and up[2] > 0.7  # image upright
    assert robot.mj.cam_fovy[ix.camera] == pytest.approx(42.5)
    assert robot.mj.cam_resolution[ix.camera].tolist() == [640, 480]
    half_fovy = np.deg2rad(robot.mj.cam_fovy[ix.camera]) / 2
    for pad in ix.pad_geoms:
        p_c = r_wc.T @ (data.geom_xpos[pad] - data.cam_xpos[ix.camera])
        assert abs(np.arctan2(p_c[1], -p_c[2])) > half_fovy  # pads outside the image


def _hold_home(robot: RobotModel, data: mujoco.MjData, dyn: RobotDynamics, gripper: float) -> None:
    """One tick of joint PD at the home angles (+ arm gravity) and a gripper target [m]."""
    ix = robot.index
    acts = np.concatenate([ix.leg_act.ravel(), ix.arm_act])
    v_idx = np.concatenate([ix.leg_v.ravel(), ix.arm_v])
    q, v = robot.mj_to_pin(data.qpos, data.qvel)
    dyn.update(q, v)
    q_idx = np.concatenate([ix.leg_q.ravel(), ix.arm_q])
    kp = np.r_[np.full(12, 3000.0), np.full(4, 300.0), np.full(3, 50.0)]  # [N m/rad]
    kd = np.r_[np.full(12, 100.0), np.full(4, 20.0), np.full(3, 2.0)]  # [N m s/rad]
    tau = kp * (robot.q_home[q_idx] - q[q_idx]) - kd * v[v_idx]
    tau[12:] += dyn.g[ix.arm_v]
    data.ctrl[acts] = tau
    data.ctrl[ix.gripper_act] = gripper


def test_closed_fingers_hold_a_bottle_by_friction() -> None:
    """A 0.52 kg, 7 cm bottle put between the open pads at home is held after closing."""
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    body = spec.worldbody.add_body(name="test_bottle")
    body.add_freejoint(name="test_bottle")
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.035, 0.1175, 0], mass=0.52)
    robot = load_robot(spec.compile())
    m, ix = robot.mj, robot.index
    data = mujoco.MjData(m)
    robot.set_home(data)
    adr = m.joint("test_bottle").qposadr[0]
    data.qpos[adr : adr + 3] = data.site_xpos[ix.site_ee]
    mujoco.mj_forward(m, data)
    dyn = RobotDynamics(robot)
    for _ in range(1500):
        _hold_home(robot, data, dyn, gripper=0.0)
        mujoco.mj_step(m, data)
    offset_after_close = data.qpos[adr : adr + 3] - data.site_xpos[ix.site_ee]
    for _ in range(1000):
        _hold_home(robot, data, dyn, gripper=0.0)
        mujoco.mj_step(m, data)
    offset = data.qpos[adr : adr + 3] - data.site_xpos[ix.site_ee]
    assert np.linalg.norm(offset_after_close) < 0.03
    assert np.linalg.norm(offset - offset_after_close) < 0.002  # no creep in 1 s [m]
    bottle_geom = m.body("test_bottle").geomadr[0]
    pairs = {(int(c.geom1), int(c.geom2)) for c in data.contact[: data.ncon]}
    for pad in ix.pad_geoms:
        assert (int(pad), bottle_geom) in pairs or (bottle_geom, int(pad)) in pairs


def test_site_jacobian_matches_finite_differences(robot: RobotModel) -> None:
    """Columns of J (pinocchio v) vs central differences of MuJoCo FK on the manifold."""
    m, ix = robot.mj, robot.index
    rng = np.random.default_rng(3)
    data = mujoco.MjData(m)
    robot.set_home(data)
    q = robot.q_home.copy()
    q[7:] += rng.uniform(-0.3, 0.3, size=q.size - 7)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    robot.pin_to_mj(q, np.zeros(robot.pin.nv), data.qpos, data.qvel)
    mujoco.mj_forward(m, data)
    dyn = RobotDynamics(robot)
    dyn.update(*robot.mj_to_pin(data.qpos, data.qvel))
    site, frame = int(ix.site_ee), int(ix.frame_ee)
    qpos0, eps = data.qpos.copy(), 1e-6
    jac_fd = np.zeros((6, robot.pin.nv))
    for k in range(robot.pin.nv):
        v = np.zeros(robot.pin.nv)
        v[k] = 1.0
        poses = []
        for sign in (1.0, -1.0):
            qvel = np.zeros(m.nv)
            robot.pin_to_mj(q, v, np.zeros(m.nq), qvel)  # qvel = T v
            qpos = qpos0.copy()
            mujoco.mj_integratePos(m, qpos, qvel, sign * eps)
            data.qpos[:] = qpos
            mujoco.mj_kinematics(m, data)
            poses.append((data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()))
        (p_plus, r_plus), (p_minus, r_minus) = poses
        jac_fd[:3, k] = (p_plus - p_minus) / (2 * eps)
        jac_fd[3:, k] = pin.log3(r_plus @ r_minus.T) / (2 * eps)
    np.testing.assert_allclose(dyn.jacobian(frame), jac_fd, atol=1e-6)


def test_jacobian_cache_follows_update(robot: RobotModel) -> None:
    dyn = RobotDynamics(robot)
    frame = int(robot.index.frame_wr)
    j_home = dyn.jacobian(frame).copy()
    q = robot.q_home.copy()
    q[robot.index.arm_q] += 0.4
    dyn.update(q, np.zeros(robot.pin.nv))
    fresh = pin.computeFrameJacobian(
        robot.pin, robot.pin.createData(), q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    assert not np.allclose(dyn.jacobian(frame), j_home)
    np.testing.assert_allclose(dyn.jacobian(frame), fresh, atol=1e-12)


def test_mass_matrix_positive_definite_and_gravity_is_bias_at_rest(robot: RobotModel) -> None:
    dyn = RobotDynamics(robot)
    assert np.linalg.eigvalsh(dyn.M).min() > 0.0
    np.testing.assert_allclose(dyn.h, dyn.g, atol=1e-9)
    assert dyn.g[2] == pytest.approx(robot.mass * 9.81, rel=1e-6)  # base z row: weight [N]


def test_batched_feet_terms_and_lazy_gravity_follow_update(robot: RobotModel) -> None:
    dyn = RobotDynamics(robot)
    feet = tuple(int(f) for f in robot.index.frame_feet)
    q = robot.q_home.copy()
    q[robot.index.leg_q.ravel()] += 0.2
    q[3:7] = np.array([0.1, -0.2, 0.3, 1.0]) / np.linalg.norm([0.1, -0.2, 0.3, 1.0])
    v = np.random.default_rng(5).normal(size=robot.pin.nv)
    g_home = dyn.g.copy()
    dyn.update(q, v)
    jacs = dyn.linear_jacobians(feet, np.zeros((12, robot.pin.nv)))
    np.testing.assert_array_equal(jacs, np.vstack([dyn.jacobian(f)[0:3] for f in feet]))
    p = dyn.frame_positions(feet, np.zeros((4, 3)))
    np.testing.assert_array_equal(p, np.array([dyn.frame_position(f) for f in feet]))
    fresh = pin.computeGeneralizedGravity(robot.pin, robot.pin.createData(), q)
    assert not np.allclose(dyn.g, g_home)
    np.testing.assert_allclose(dyn.g, fresh, atol=1e-9)
    np.testing.assert_allclose(dyn.base_position, q[0:3], atol=0.0)
    np.testing.assert_allclose(dyn.base_rotation, pin.Quaternion(q[3:7]).matrix(), atol=1e-12)
