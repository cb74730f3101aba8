"""The controller stack shared by the tasks that servo on the camera (mission, servo)."""

from __future__ import annotations

from dataclasses import dataclass

from sag_app.control.arm import ArmController, home_arm_reference
from sag_app.control.locomotion import LocomotionController
from sag_app.control.visual_servo import VisualServo
from sag_app.control.whole_body import WholeBodyController
from sag_app.errors import ConfigError
from sag_app.tasks.base import TaskContext


@dataclass(frozen=True)
class ServoStack:
    """Whole-body controller (locomotion + arm + gripper) and the visual servo on its camera."""

    arm: ArmController
    legs: LocomotionController
    controller: WholeBodyController
    servo: VisualServo


def build_servo_stack(ctx: TaskContext, *, servo_active: bool) -> ServoStack:
    """Build the stack from the scenario; the arm reference starts at the home pose."""
    scenario, robot = ctx.scenario, ctx.robot
    if ctx.camera is None:
        raise ConfigError(f"{scenario.name}: this task needs the camera (camera.enabled = true)")
    arm = ArmController(robot, scenario.arm)
    legs = LocomotionController(robot, scenario.locomotion)
    controller = WholeBodyController(robot, arm, legs)
    ctx.refs.arm = home_arm_reference(robot)
    servo = VisualServo(robot, scenario.arm.ibvs, ctx.camera, scenario.arm.mode,
                        arm.joint_target, active=servo_active, dynamics=controller.dyn)  # fmt: skip
    return ServoStack(arm, legs, controller, servo)
