"""One loader for both models of the robot: MuJoCo (simulation) and pinocchio (control).

Both are built from ``models/robot.xml``; names (:mod:`sag_app.robot.names`) are resolved to
indices once, into the frozen :class:`RobotIndex`. The MuJoCo model may be a whole world (scene,
props with their own free joints): nothing assumes the robot starts at index 0.

Conventions of the two free joints (converted by :meth:`RobotModel.mj_to_pin`):

* MuJoCo ``qpos``: ``[p (3), quat wxyz (4)]``; ``qvel``: ``[v_world (3), omega_local (3)]``.
* pinocchio ``q``: ``[p (3), quat xyzw (4)]``; ``v``: ``[v_local (3), omega_local (3)]``.

So ``qvel = T v`` with ``T = blockdiag(R_wb, I)``: mass matrices map as ``M_pin = T^T M_mj T``,
generalised forces as ``f_pin = T^T f_mj`` and Jacobians as ``J_pin = J_mj T``. Because ``T``
depends on the base orientation, accelerations differ by more than ``T``:
``qacc = T a + [R_wb (omega_b x v_b); 0]``, hence ``h_pin = T^T (qfrc_bias + M_mj dT/dt v)``
(tested in ``tests/test_pin_vs_mujoco.py``).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sag_app.compiled import kernel
from sag_app.errors import ModelError
from sag_app.resources import data_dir
from sag_app.robot.index import RobotIndex, resolve_index

__all__ = [
    "ROBOT_XML",
    "SCENE_XML",
    "STANDING_KEY",
    "RobotIndex",
    "RobotModel",
    "load_robot",
    "models_dir",
]

_log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def models_dir() -> Path:
    """The shipped ``models/`` directory (see :mod:`sag_app.resources`).

    Raises:
        MissingDataError: if no ``models/robot.xml`` is found.
    """
    return data_dir("models")


ROBOT_XML: Path = models_dir() / "robot.xml"
SCENE_XML: Path = models_dir() / "scene.xml"
HOME_KEY = "home"
STANDING_KEY = "standing"
_MINVAL = 1e-15  # MuJoCo's mjMINVAL


@dataclass(frozen=True, eq=False)
class RobotModel:
    """The robot inside a MuJoCo world, its pinocchio model and the name → index maps.

    Attributes:
        mj: the MuJoCo model of the whole world.
        pin: the pinocchio model of the robot alone (free flyer first, joints in file order).
        index: resolved indices (MuJoCo and pinocchio).
        mass: total robot mass [kg].
        q_home: home configuration, pinocchio convention (nq,): the posture the controllers
            refer to, the feet 6 mm above the floor.
        ctrl_home: actuator commands that hold the gripper open at home, robot order (nu,).
        q_standing: the ``standing`` keyframe, pinocchio convention (nq,): the home posture
            settled on a flat floor at rest (:mod:`sag_app.robot.standing`), where runs start.
    """

    mj: mujoco.MjModel
    pin: pin.Model
    index: RobotIndex
    mass: float
    q_home: FloatArray
    ctrl_home: FloatArray
    q_standing: FloatArray

    def mj_to_pin(
        self,
        qpos: FloatArray,
        qvel: FloatArray,
        q_out: FloatArray | None = None,
        v_out: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Robot configuration and velocity in pinocchio's convention from world ``qpos, qvel``.

        Args:
            qpos: MuJoCo world configuration (mj.nq,).
            qvel: MuJoCo world velocity (mj.nv,).
            q_out: optional preallocated (pin.nq,) output.
            v_out: optional preallocated (pin.nv,) output.

        Returns:
            ``(q, v)``: base position [m], unit quaternion xyzw, joints [rad | m]; base linear
            [m/s] and angular [rad/s] velocity in the base frame, joint rates.
        """
        q = np.empty(self.pin.nq) if q_out is None else q_out
        v = np.empty(self.pin.nv) if v_out is None else v_out
        jq, jv = self._joint_indices
        _mj_to_pin_kernel(qpos, qvel, self.index.root_qpos, self.index.root_qvel, jq, jv, q, v)
        return q, v

    @cached_property
    def _joint_indices(self) -> tuple[IntArray, IntArray]:
        """``index.joint_qpos`` / ``joint_qvel`` as flat integer arrays (the kernel's)."""
        ix = self.index
        return (np.asarray(ix.joint_qpos, dtype=np.intp).ravel(),
                np.asarray(ix.joint_qvel, dtype=np.intp).ravel())  # fmt: skip

    def pin_to_mj(self, q: FloatArray, v: FloatArray, qpos: FloatArray, qvel: FloatArray) -> None:
        """Write the robot part of world ``qpos, qvel`` (in place) from pinocchio ``q, v``.

        Args:
            q: pinocchio configuration (pin.nq,).
            v: pinocchio velocity (pin.nv,).
            qpos: MuJoCo world configuration (mj.nq,), modified.
            qvel: MuJoCo world velocity (mj.nv,), modified.
        """
        ix = self.index
        a, b = ix.root_qpos, ix.root_qvel
        quat = np.array([q[6], q[3], q[4], q[5]])
        mujoco.mju_normalize4(quat)
        qpos[a : a + 3] = q[0:3]
        qpos[a + 3 : a + 7] = quat
        qpos[ix.joint_qpos] = q[7:]
        v_world = np.empty(3)
        mujoco.mju_rotVecQuat(v_world, np.ascontiguousarray(v[0:3]), quat)  # R v
        qvel[b : b + 3] = v_world
        qvel[b + 3 : b + 6] = v[3:6]
        qvel[ix.joint_qvel] = v[6:]

    def home_qpos(self) -> FloatArray:
        """World configuration (mj.nq,): ``qpos0`` of the world with the robot at home."""
        qpos = np.array(self.mj.qpos0)
        self.pin_to_mj(self.q_home, np.zeros(self.pin.nv), qpos, np.zeros(self.mj.nv))
        return qpos

    def set_home(self, data: mujoco.MjData) -> None:
        """Put the robot of a world ``data`` in the home pose at rest (other bodies untouched).

        Writes qpos/qvel of the robot and ``ctrl`` of its actuators (gripper open), then runs
        ``mj_forward``. Works for any world, with or without the ``home`` keyframe.
        """
        self._set(self.q_home, data)

    def set_standing(self, data: mujoco.MjData) -> None:
        """As :meth:`set_home`, in the ``standing`` keyframe: the robot on the floor at rest."""
        self._set(self.q_standing, data)

    def _set(self, q: FloatArray, data: mujoco.MjData) -> None:
        self.pin_to_mj(q, np.zeros(self.pin.nv), data.qpos, data.qvel)
        data.ctrl[self.index.actuators] = self.ctrl_home
        mujoco.mj_forward(self.mj, data)

    def base_velocity_map(self, qpos: FloatArray) -> FloatArray:
        """``T`` (6, 6) with ``qvel_base = T v_base`` (MuJoCo ← pinocchio), see module doc."""
        a = self.index.root_qpos
        quat = np.array(qpos[a + 3 : a + 7])
        mujoco.mju_normalize4(quat)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        t_map = np.eye(6)
        t_map[0:3, 0:3] = rot.reshape(3, 3)
        return t_map


def load_robot(world: mujoco.MjModel | None = None) -> RobotModel:
    """Build the robot's MuJoCo and pinocchio models and resolve every name once.

    Args:
        world: the MuJoCo model of the world that contains the robot (unprefixed names);
            ``None`` loads ``models/scene.xml``.

    Returns:
        The :class:`RobotModel`.

    Raises:
        ModelError: a name of :mod:`sag_app.robot.names` is missing, listing the valid names,
            or the two models disagree on the joints.
    """
    mj_model = mujoco.MjModel.from_xml_path(str(SCENE_XML)) if world is None else world
    pin_model = pin.buildModelFromMJCF(str(ROBOT_XML))
    index = resolve_index(mj_model, pin_model)
    _copy_effort_limits(mj_model, pin_model, index)
    mass = float(mj_model.body_subtreemass[index.trunk_body])
    q_home, ctrl_home, q_standing = _keyframes_of_robot_file(pin_model)
    _log.info("robot loaded: %.2f kg, pinocchio nq=%d nv=%d", mass, pin_model.nq, pin_model.nv)
    return RobotModel(mj_model, pin_model, index, mass, q_home, ctrl_home, q_standing)


def _keyframes_of_robot_file(pin_model: pin.Model) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``q_home``, ``ctrl_home`` and ``q_standing`` from the ``home`` and ``standing``
    keyframes of ``robot.xml`` (robot-only model)."""
    robot_only = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    index = resolve_index(robot_only, pin_model)
    data = mujoco.MjData(robot_only)
    probe = RobotModel(robot_only, pin_model, index, 0.0, np.empty(0), np.empty(0), np.empty(0))

    def reset_to(name: str) -> FloatArray:
        """``data`` reset to the keyframe ``name``; its configuration, read-only."""
        key = mujoco.mj_name2id(robot_only, mujoco.mjtObj.mjOBJ_KEY, name)
        if key < 0:
            raise ModelError(f"{ROBOT_XML}: no keyframe named {name!r}")
        mujoco.mj_resetDataKeyframe(robot_only, data, key)
        q, _ = probe.mj_to_pin(data.qpos, data.qvel)
        q.setflags(write=False)
        return q

    q_home = reset_to(HOME_KEY)
    ctrl_home = np.array(data.ctrl[index.actuators], dtype=np.float64)
    ctrl_home.setflags(write=False)
    return q_home, ctrl_home, reset_to(STANDING_KEY)


def _copy_effort_limits(mj_model: mujoco.MjModel, pin_model: pin.Model, ix: RobotIndex) -> None:
    """Pinocchio's ``effortLimit``: torque ``ctrlrange`` [N m], finger ``forcerange`` [N]."""
    torque_act = np.concatenate([ix.leg_act.ravel(), ix.arm_act])
    effort = np.array(pin_model.effortLimit)
    effort[np.concatenate([ix.leg_v.ravel(), ix.arm_v])] = np.abs(
        mj_model.actuator_ctrlrange[torque_act]
    ).max(axis=1)
    effort[ix.finger_v] = np.abs(mj_model.actuator_forcerange[ix.gripper_act]).max(axis=1)
    pin_model.effortLimit = effort


@kernel
def _mj_to_pin_kernel(
    qpos: FloatArray, qvel: FloatArray, a: int, b: int, jq: IntArray, jv: IntArray,
    q: FloatArray, v: FloatArray,
) -> None:  # fmt: skip
    """:meth:`RobotModel.mj_to_pin`, compiled (numba): the base quaternion normalised as
    ``mju_normalize4`` does (unit when its norm is below 1e-15, left alone when within 1e-15 of
    1) and reordered xyzw, the world linear velocity rotated into the base by the conjugate
    quaternion (``mju_rotVecQuat``'s formula), the joints gathered."""
    w, x, y, z = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if norm < _MINVAL:
        w, x, y, z = 1.0, 0.0, 0.0, 0.0
    elif abs(norm - 1.0) > _MINVAL:
        inv = 1.0 / norm
        w, x, y, z = w * inv, x * inv, y * inv, z * inv
    q[0], q[1], q[2] = qpos[a], qpos[a + 1], qpos[a + 2]
    q[3], q[4], q[5], q[6] = x, y, z, w
    # R^T v_world: the rotation by the conjugate (w, -x, -y, -z): t = w v + c x v, r = v + 2 c x t
    cx, cy, cz = -x, -y, -z
    v0, v1, v2 = qvel[b], qvel[b + 1], qvel[b + 2]
    if v0 == 0.0 and v1 == 0.0 and v2 == 0.0:
        v[0], v[1], v[2] = 0.0, 0.0, 0.0
    else:
        t0 = w * v0 + cy * v2 - cz * v1
        t1 = w * v1 + cz * v0 - cx * v2
        t2 = w * v2 + cx * v1 - cy * v0
        v[0] = v0 + 2.0 * (cy * t2 - cz * t1)
        v[1] = v1 + 2.0 * (cz * t0 - cx * t2)
        v[2] = v2 + 2.0 * (cx * t1 - cy * t0)
    v[3], v[4], v[5] = qvel[b + 3], qvel[b + 4], qvel[b + 5]
    for k in range(jq.shape[0]):
        q[7 + k] = qpos[jq[k]]
    for k in range(jv.shape[0]):
        v[6 + k] = qvel[jv[k]]
