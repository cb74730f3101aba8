"""MuJoCo and pinocchio agree on the robot's dynamics (same MJCF, two engines).

At random configurations and velocities: joint-space mass matrix, bias forces, frame
Jacobians, frame poses and velocities of WR, end-effector, camera, shoulder and the feet, and the
total mass. The free-joint velocity conventions differ (MuJoCo: world linear velocity; pinocchio:
local), so MuJoCo quantities are mapped through ``qvel = T v`` (see ``sag_app.robot.model``).
"""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np
import pytest
from numpy.typing import NDArray

from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import ROBOT_XML, RobotModel, load_robot

N_SAMPLES = 24
RTOL = 1e-6

# a world in which a free box comes BEFORE the robot: every robot index is shifted
WORLD_WITH_BOX = f"""
<mujoco>
  <worldbody>
    <body name="box" pos="2 0 0.5">
      <freejoint name="box_free"/>
      <geom type="box" size="0.05 0.05 0.05" mass="1"/>
    </body>
  </worldbody>
  <include file="{ROBOT_XML}"/>
</mujoco>
"""


def _world(kind: str) -> mujoco.MjModel:
    if kind == "robot":
        return mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    return mujoco.MjModel.from_xml_string(WORLD_WITH_BOX)


@pytest.fixture(scope="module", params=["robot", "box_first"])
def robot(request: pytest.FixtureRequest) -> RobotModel:
    return load_robot(_world(request.param))


def _rel_err(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """max |a - b| / max |b| (b is the reference)."""
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-12))


def _random_state(
    robot: RobotModel, rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Random world qpos/qvel: joints within range (±pi if unlimited), random base pose."""
    m = robot.mj
    qpos = m.qpos0.copy()
    qvel = rng.normal(size=m.nv)
    model = robot.pin
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    q = rng.uniform(lo, hi)
    q[0:3] = rng.uniform(-1.0, 1.0, size=3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    v = rng.normal(size=model.nv) * 2.0
    robot.pin_to_mj(q, v, qpos, qvel)
    return qpos, qvel


def _robot_dofs(robot: RobotModel) -> NDArray[np.intp]:
    """MuJoCo dof addresses in pinocchio v order."""
    b = robot.index.root_qvel
    return np.concatenate([np.arange(b, b + 6), robot.index.joint_qvel])


State = tuple[
    mujoco.MjData, RobotDynamics, NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]
]


def _states(robot: RobotModel) -> Iterator[State]:
    """Yield (data, dyn, robot dofs, T, v) at N_SAMPLES seeded random states."""
    rng = np.random.default_rng(20260101)
    data = mujoco.MjData(robot.mj)
    dyn = RobotDynamics(robot)
    dofs = _robot_dofs(robot)
    for _ in range(N_SAMPLES):
        data.qpos[:], data.qvel[:] = _random_state(robot, rng)
        mujoco.mj_forward(robot.mj, data)
        q, v = robot.mj_to_pin(data.qpos, data.qvel)
        dyn.update(q, v)
        t_map = np.eye(robot.pin.nv)
        t_map[0:6, 0:6] = robot.base_velocity_map(data.qpos)
        yield data, dyn, dofs, t_map, v


def test_mass_matrix_and_bias_agree(robot: RobotModel) -> None:
    full = np.zeros((robot.mj.nv, robot.mj.nv))
    for data, dyn, dofs, t_map, v in _states(robot):
        mujoco.mj_fullM(robot.mj, data, full)  # MuJoCo 4 signature: (m, d, dst)
        m_robot = full[np.ix_(dofs, dofs)]
        m_mj = t_map.T @ m_robot @ t_map
        # qvel = T v  =>  qacc = T a + dT/dt v, with dT/dt v = [R (omega x v_local); 0]:
        # h_pin = T^T (qfrc_bias + M_mj dT/dt v)
        t_dot_v = np.zeros(len(dofs))
        t_dot_v[0:3] = t_map[0:3, 0:3] @ np.cross(v[3:6], v[0:3])
        h_mj = t_map.T @ (data.qfrc_bias[dofs] + m_robot @ t_dot_v)
        assert np.array_equal(dyn.M, dyn.M.T)
        assert _rel_err(dyn.M, m_mj) <= RTOL
        assert _rel_err(dyn.h, h_mj) <= RTOL


def test_frame_jacobians_poses_velocities_agree(robot: RobotModel) -> None:
    ix = robot.index
    pairs = [
        (ix.site_wr, ix.frame_wr),
        (ix.site_ee, ix.frame_ee),
        (ix.site_camera, ix.frame_camera),
        (ix.site_shoulder, ix.frame_shoulder),
        *zip(ix.foot_sites, ix.frame_feet, strict=True),
    ]
    jacp = np.zeros((3, robot.mj.nv))
    jacr = np.zeros((3, robot.mj.nv))
    twist_mj = np.zeros(6)
    for data, dyn, dofs, t_map, v in _states(robot):
        for site, frame in pairs:
            mujoco.mj_jacSite(robot.mj, data, jacp, jacr, int(site))
            jac_mj = np.vstack([jacp, jacr])[:, dofs] @ t_map
            jac_pin = dyn.jacobian(int(frame))
            assert _rel_err(jac_pin, jac_mj) <= RTOL
            np.testing.assert_allclose(
                dyn.frame_position(int(frame)), data.site_xpos[site], atol=1e-9
            )
            rot_mj = data.site_xmat[site].reshape(3, 3)
            np.testing.assert_allclose(dyn.frame_rotation(int(frame)), rot_mj, atol=1e-9)
            mujoco.mj_objectVelocity(
                robot.mj, data, mujoco.mjtObj.mjOBJ_SITE, int(site), twist_mj, 0
            )
            twist_pin = dyn.frame_velocity(int(frame))
            np.testing.assert_allclose(twist_pin[:3], twist_mj[3:], atol=1e-8)
            np.testing.assert_allclose(twist_pin[3:], twist_mj[:3], atol=1e-8)
            np.testing.assert_allclose(twist_pin, jac_pin @ v, atol=1e-8)


def test_camera_frame_is_the_mujoco_camera(robot: RobotModel) -> None:
    cam = robot.index.camera
    for data, dyn, *_ in _states(robot):
        frame = robot.index.frame_camera
        np.testing.assert_allclose(dyn.frame_position(frame), data.cam_xpos[cam], atol=1e-9)
        np.testing.assert_allclose(
            dyn.frame_rotation(frame), data.cam_xmat[cam].reshape(3, 3), atol=1e-9
        )


def test_total_mass_agrees(robot: RobotModel) -> None:
    mass_pin = sum(inertia.mass for inertia in robot.pin.inertias)
    assert mass_pin == pytest.approx(robot.mass, rel=1e-12)
    assert robot.mass == pytest.approx(
        float(robot.mj.body_subtreemass[robot.index.trunk_body]), rel=1e-12
    )


def test_conversion_round_trip(robot: RobotModel) -> None:
    rng = np.random.default_rng(7)
    qpos, qvel = _random_state(robot, rng)
    q, v = robot.mj_to_pin(qpos, qvel)
    qpos2 = robot.mj.qpos0.copy()
    qvel2 = np.zeros(robot.mj.nv)
    robot.pin_to_mj(q, v, qpos2, qvel2)
    dofs = _robot_dofs(robot)
    np.testing.assert_allclose(qvel2[dofs], qvel[dofs], atol=1e-12)
    a = robot.index.root_qpos
    robot_qpos = np.concatenate([np.arange(a, a + 7), robot.index.joint_qpos])
    np.testing.assert_allclose(qpos2[robot_qpos], qpos[robot_qpos], atol=1e-12)
