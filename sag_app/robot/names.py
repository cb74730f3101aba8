"""Names in ``models/robot.xml`` that the code relies on: the contract between model and code.

Every id is resolved from these names once, at load time (see :mod:`sag_app.robot.model`);
no other module hard-codes an index.
"""

from __future__ import annotations

from typing import Final, Literal

LegName = Literal["FL", "FR", "RL", "RR"]
LEGS: Final[tuple[LegName, ...]] = ("FL", "FR", "RL", "RR")
LEG_JOINTS: Final[tuple[str, ...]] = ("HAA", "HFE", "KFE")

#: the free joint of the trunk and the trunk body
ROOT_JOINT: Final = "root"
TRUNK_BODY: Final = "trunk"

#: arm joints J1..J7 (Kinova Gen3 order); Shelbow = J1..J4, wrist = J5..J7 (paper Sec. II-D)
ARM_JOINTS: Final[tuple[str, ...]] = tuple(f"arm_j{i}" for i in range(1, 8))
SHELBOW_JOINTS: Final[tuple[str, ...]] = ARM_JOINTS[:4]
WRIST_JOINTS: Final[tuple[str, ...]] = ARM_JOINTS[4:]
ARM_BASE_BODY: Final = "arm_base"
FOREARM_BODY: Final = "arm_forearm"

#: gripper: two slide fingers, position actuators with a force limit
FINGER_JOINTS: Final[tuple[str, ...]] = ("finger_left", "finger_right")
GRIPPER_ACTUATORS: Final[tuple[str, ...]] = ("finger_left", "finger_right")
FINGER_PAD_GEOMS: Final[tuple[str, ...]] = ("pad_left", "pad_right")

#: sites (pinocchio turns sites into frames)
SITE_WR: Final = "wr"  # wrist point WR: the J6 origin
SITE_EE: Final = "ee"  # end-effector / grasp centre between the pads
SITE_CAMERA: Final = "camera"  # same pose as the camera below
SITE_SHOULDER: Final = "shoulder"  # J2 origin: the "shoulder" of eq. 14


def foot_site(leg: LegName) -> str:
    """Site at the centre of a foot sphere."""
    return f"{leg}_foot"


def foot_geom(leg: LegName) -> str:
    """Collision sphere of a foot."""
    return f"{leg}_foot"


def leg_joint(leg: LegName, joint: str) -> str:
    """Joint name, e.g. ``leg_joint("FL", "HFE") == "FL_HFE"``."""
    return f"{leg}_{joint}"


#: MuJoCo camera (looks along its local -z, +y up)
CAMERA: Final = "eye_in_hand"

#: torque actuators carry the name of the joint they drive
#: layout of the robot command vector (= robot actuator order): legs FL, FR, RL, RR x (HAA, HFE,
#: KFE) torques [N m], arm J1..J7 torques [N m], finger position targets [m]
N_COMMANDS: Final = 21
CMD_LEGS: Final[tuple[tuple[int, int, int], ...]] = tuple(
    (3 * i, 3 * i + 1, 3 * i + 2) for i in range(4)
)
CMD_ARM: Final[tuple[int, ...]] = tuple(range(12, 19))
CMD_GRIPPER: Final[tuple[int, ...]] = (19, 20)
