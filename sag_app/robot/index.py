"""Name → index maps of the robot in a MuJoCo world and in its pinocchio model.

Resolved once at load time (:func:`resolve_index`) into the frozen :class:`RobotIndex`; no other
module hard-codes an index. Every name comes from :mod:`sag_app.robot.names`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sag_app.errors import ModelError
from sag_app.robot import names

__all__ = ["RobotIndex", "resolve_index"]

IntArray = NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class RobotIndex:
    """Indices of the robot, resolved from names once (read-only arrays).

    MuJoCo indices refer to the world model; pinocchio indices (``*_q``, ``*_v``, ``frame_*``)
    to the robot-only pinocchio model. Joint arrays are in pinocchio joint order.

    Attributes:
        root_qpos: qpos address of the free joint (7 entries: pos, quat wxyz).
        root_qvel: qvel address of the free joint (6 entries: v_world, omega_local).
        joint_qpos: (nq_pin - 7,) MuJoCo qpos address of pinocchio q[7:].
        joint_qvel: (nv_pin - 6,) MuJoCo qvel address of pinocchio v[6:].
        actuators: (21,) actuator ids: legs FL, FR, RL, RR x (HAA, HFE, KFE), arm J1..J7, fingers.
        leg_act, arm_act, gripper_act: (4, 3), (7,), (2,) views of ``actuators``.
        leg_q, leg_v: (4, 3) pinocchio q / v index per leg (FL, FR, RL, RR) and joint.
        arm_q, arm_v: (7,) J1..J7; shelbow_q/_v (4,) J1..J4 and wrist_q/_v (3,) J5..J7
            (paper Sec. II-D).
        finger_q, finger_v: (2,) left, right.
        trunk_body, arm_base_body, forearm_body: MuJoCo body ids.
        foot_geoms: (4,) foot sphere geoms; pad_geoms: (2,) finger pads.
        site_wr, site_ee, site_camera, site_shoulder: MuJoCo site ids; foot_sites (4,).
        camera: MuJoCo camera id of the eye-in-hand camera.
        frame_wr, frame_ee, frame_camera, frame_shoulder: pinocchio frame ids; frame_feet (4,).
    """

    root_qpos: int
    root_qvel: int
    joint_qpos: IntArray
    joint_qvel: IntArray
    actuators: IntArray
    leg_act: IntArray
    arm_act: IntArray
    gripper_act: IntArray
    leg_q: IntArray
    leg_v: IntArray
    arm_q: IntArray
    arm_v: IntArray
    shelbow_q: IntArray
    shelbow_v: IntArray
    wrist_q: IntArray
    wrist_v: IntArray
    finger_q: IntArray
    finger_v: IntArray
    trunk_body: int
    arm_base_body: int
    forearm_body: int
    foot_geoms: IntArray
    pad_geoms: IntArray
    site_wr: int
    site_ee: int
    site_camera: int
    site_shoulder: int
    foot_sites: IntArray
    camera: int
    frame_wr: int
    frame_ee: int
    frame_camera: int
    frame_shoulder: int
    frame_feet: IntArray


_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


def _frozen(values: list[int] | list[list[int]]) -> IntArray:
    array = np.asarray(values, dtype=np.intp)
    array.setflags(write=False)
    return array


def _mj_id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    """MuJoCo id of a named object; ModelError listing the valid names if it is missing."""
    idx = mujoco.mj_name2id(model, obj, name)
    if idx < 0:
        count = {
            mujoco.mjtObj.mjOBJ_JOINT: model.njnt,
            mujoco.mjtObj.mjOBJ_BODY: model.nbody,
            mujoco.mjtObj.mjOBJ_GEOM: model.ngeom,
            mujoco.mjtObj.mjOBJ_SITE: model.nsite,
            mujoco.mjtObj.mjOBJ_ACTUATOR: model.nu,
            mujoco.mjtObj.mjOBJ_CAMERA: model.ncam,
        }[obj]
        valid = sorted(n for i in range(count) if (n := mujoco.mj_id2name(model, obj, i)))
        kind = obj.name.removeprefix("mjOBJ_").lower()
        raise ModelError(f"MuJoCo model has no {kind} named {name!r}; valid names: {valid}")
    return int(idx)


def _pin_joint(model: pin.Model, name: str) -> int:
    if not model.existJointName(name):
        raise ModelError(
            f"pinocchio model has no joint named {name!r}; valid names: {list(model.names)}"
        )
    return int(model.getJointId(name))


def _pin_frame(model: pin.Model, name: str) -> int:
    if not model.existFrame(name, pin.FrameType.OP_FRAME):
        valid = [f.name for f in model.frames if f.type == pin.FrameType.OP_FRAME]
        raise ModelError(f"pinocchio model has no site frame named {name!r}; valid names: {valid}")
    return int(model.getFrameId(name, pin.FrameType.OP_FRAME))


def _actuator(model: mujoco.MjModel, name: str) -> int:
    """Actuator id, checked to drive the joint of the same name (names contract)."""
    act = _mj_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
    joint = _mj_id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if int(model.actuator_trnid[act, 0]) != joint:
        raise ModelError(f"actuator {name!r} does not drive joint {name!r}")
    return act


def resolve_index(mj_model: mujoco.MjModel, pin_model: pin.Model) -> RobotIndex:
    """Resolve every name of :mod:`sag_app.robot.names` in both models.

    Raises:
        ModelError: a name is missing (the message lists the valid names) or the joints of the
            two models differ in type.
    """
    jnt, body = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_BODY
    geom, site = mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_SITE
    root = _mj_id(mj_model, jnt, names.ROOT_JOINT)
    if int(mj_model.jnt_type[root]) != int(mujoco.mjtJoint.mjJNT_FREE):
        raise ModelError(f"joint {names.ROOT_JOINT!r} must be a free joint")
    joint_qpos, joint_qvel = [], []
    for jid in range(2, pin_model.njoints):  # 0 universe, 1 root free flyer
        if pin_model.joints[jid].nq != 1:
            raise ModelError(f"pinocchio joint {pin_model.names[jid]!r} is not 1-DoF")
        mj_joint = _mj_id(mj_model, jnt, pin_model.names[jid])
        if int(mj_model.jnt_type[mj_joint]) not in _ONE_DOF:
            raise ModelError(f"MuJoCo joint {pin_model.names[jid]!r} is not a hinge or slide")
        joint_qpos.append(int(mj_model.jnt_qposadr[mj_joint]))
        joint_qvel.append(int(mj_model.jnt_dofadr[mj_joint]))

    def q_of(name: str) -> int:
        return int(pin_model.joints[_pin_joint(pin_model, name)].idx_q)

    def v_of(name: str) -> int:
        return int(pin_model.joints[_pin_joint(pin_model, name)].idx_v)

    legs = [[names.leg_joint(leg, j) for j in names.LEG_JOINTS] for leg in names.LEGS]
    arm, fingers = list(names.ARM_JOINTS), list(names.FINGER_JOINTS)
    leg_act = [[_actuator(mj_model, n) for n in leg] for leg in legs]
    arm_act = [_actuator(mj_model, n) for n in arm]
    gripper_act = [_actuator(mj_model, n) for n in names.GRIPPER_ACTUATORS]
    feet = [names.foot_site(leg) for leg in names.LEGS]
    return RobotIndex(
        root_qpos=int(mj_model.jnt_qposadr[root]),
        root_qvel=int(mj_model.jnt_dofadr[root]),
        joint_qpos=_frozen(joint_qpos),
        joint_qvel=_frozen(joint_qvel),
        actuators=_frozen([a for leg in leg_act for a in leg] + arm_act + gripper_act),
        leg_act=_frozen(leg_act),
        arm_act=_frozen(arm_act),
        gripper_act=_frozen(gripper_act),
        leg_q=_frozen([[q_of(n) for n in leg] for leg in legs]),
        leg_v=_frozen([[v_of(n) for n in leg] for leg in legs]),
        arm_q=_frozen([q_of(n) for n in arm]),
        arm_v=_frozen([v_of(n) for n in arm]),
        shelbow_q=_frozen([q_of(n) for n in names.SHELBOW_JOINTS]),
        shelbow_v=_frozen([v_of(n) for n in names.SHELBOW_JOINTS]),
        wrist_q=_frozen([q_of(n) for n in names.WRIST_JOINTS]),
        wrist_v=_frozen([v_of(n) for n in names.WRIST_JOINTS]),
        finger_q=_frozen([q_of(n) for n in fingers]),
        finger_v=_frozen([v_of(n) for n in fingers]),
        trunk_body=_mj_id(mj_model, body, names.TRUNK_BODY),
        arm_base_body=_mj_id(mj_model, body, names.ARM_BASE_BODY),
        forearm_body=_mj_id(mj_model, body, names.FOREARM_BODY),
        foot_geoms=_frozen([_mj_id(mj_model, geom, names.foot_geom(leg)) for leg in names.LEGS]),
        pad_geoms=_frozen([_mj_id(mj_model, geom, n) for n in names.FINGER_PAD_GEOMS]),
        site_wr=_mj_id(mj_model, site, names.SITE_WR),
        site_ee=_mj_id(mj_model, site, names.SITE_EE),
        site_camera=_mj_id(mj_model, site, names.SITE_CAMERA),
        site_shoulder=_mj_id(mj_model, site, names.SITE_SHOULDER),
        foot_sites=_frozen([_mj_id(mj_model, site, n) for n in feet]),
        camera=_mj_id(mj_model, mujoco.mjtObj.mjOBJ_CAMERA, names.CAMERA),
        frame_wr=_pin_frame(pin_model, names.SITE_WR),
        frame_ee=_pin_frame(pin_model, names.SITE_EE),
        frame_camera=_pin_frame(pin_model, names.SITE_CAMERA),
        frame_shoulder=_pin_frame(pin_model, names.SITE_SHOULDER),
        frame_feet=_frozen([_pin_frame(pin_model, n) for n in feet]),
    )
