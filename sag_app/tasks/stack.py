"""The controller stack shared by the tasks that servo on the camera (mission, servo)."""

from __future__ import annotations

from dataclasses import dataclass

from sag_app.control.arm import ArmController, home_arm_reference
from sag_app.control.locomotion import LocomotionController
from sag_app.control.visual_servo import VisualServo
from sag_app.control.whole_body import WholeBodyController
from sag_app.errors import ConfigError
from sag_app.robot.names import CAMERA
from sag_app.sim.camera import CameraSensor
from sag_app.tasks.base import TaskContext
from sag_app.vision.camera_model import Intrinsics


@dataclass(frozen=True)
class ServoStack:
    """Whole-body controller (locomotion + arm + visual servo + gripper) and its camera."""

    arm: ArmController
    legs: LocomotionController
    controller: WholeBodyController
    servo: VisualServo
    camera: CameraSensor


def build_servo_stack(ctx: TaskContext) -> ServoStack:
    """Build the stack from the scenario; the arm reference starts at the home pose (HOLD)."""
    scenario, robot = ctx.scenario, ctx.robot
    if ctx.camera is None:
        raise ConfigError(f"{scenario.name}: this task needs the camera (camera.enabled = true)")
    arm = ArmController(robot, scenario.arm)
    legs = LocomotionController(robot, scenario.locomotion)
    cam = ctx.camera.params
    k = Intrinsics.from_mujoco(robot.mj, CAMERA, cam.width, cam.height)
    servo = VisualServo(robot, scenario.arm.ibvs, scenario.arm.mode,
                        frame_period_s=ctx.camera.period_s, dt=scenario.sim.timestep_s,
                        image_half=(k.cx / k.fx, k.cy / k.fy))  # fmt: skip
    controller = WholeBodyController(robot, arm, legs, servo=servo, detections=ctx.camera)
    ctx.refs.arm = home_arm_reference(robot)
    return ServoStack(arm, legs, controller, servo, ctx.camera)
