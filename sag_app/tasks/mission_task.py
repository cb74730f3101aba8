"""The mission task: the behaviour tree runs Search-Approach-Grasp on the whole-body controller.

Pieces: :class:`~sag_app.control.whole_body.WholeBodyController` (locomotion + arm + visual
servo + gripper; the servo layer drives the wrist when a leaf asks for IBVS or LOOK), the camera
handler (it publishes the detections the servo and the tree read), the tree as a consumer every
``tree_period_s`` of sim time (its leaves are the only writers of the references), and a
:class:`GraspMonitor` that decides ``success``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sag_app.control.visual_servo import ServoSample
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.failure import classify_failure
from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.sim.consumer import ConsumerPort
from sag_app.sim.loop import Handler
from sag_app.sim.object_params import KIND_SHAPES
from sag_app.sim.objects import target_body
from sag_app.tasks.base import TaskContext, TaskParts
from sag_app.tasks.grasp_monitor import GraspMonitor
from sag_app.tasks.interaction import ArmContactPeak, BodyCollisions
from sag_app.tasks.mission_figures import MissionFigures
from sag_app.tasks.stack import build_servo_stack
from sag_app.tasks.tree_driver import TreeDriver


def visible_feature_rms(samples: Sequence[ServoSample]) -> float | None:
    """RMS of ‖(x, y)‖ over the frames with the object in view (None: never seen)."""
    err = [float(np.hypot(s.e[0], s.e[1])) for s in samples if s.visible]
    return float(np.sqrt(np.mean(np.square(err)))) if err else None


def build(ctx: TaskContext) -> TaskParts:
    """The mission task."""
    scenario, robot = ctx.scenario, ctx.robot
    stack = build_servo_stack(ctx)
    servo, legs = stack.servo, stack.legs
    mission = MissionContext(
        scenario.mission, ArmGeometry.of(robot), kinds=KIND_SHAPES,
        target_kind=scenario.target.kind.value,
    )  # fmt: skip
    if scenario.mission.obstacles.enabled and stack.camera.params.points_every > 0:
        mission.obstacles = ObstacleMap(scenario.mission.obstacles)
    driver = TreeDriver(
        robot, mission, stack.camera, lambda: legs.monitor.tripped, servo.take_demand,
        scenario.sim.tree_period_s,
    )  # fmt: skip
    driver.setup(ctx.refs)
    period = round(scenario.sim.tree_period_s / scenario.sim.timestep_s)
    tree = ConsumerPort("tree", driver, period, lockstep=not scenario.sim.realtime)
    end_after = scenario.mission.end_after_success_s
    target = target_body(scenario.world, scenario.target)
    monitor = GraspMonitor(
        ctx.model, robot, ctx.people_holding, end_after, lambda: driver.ticker.done, target
    )
    contacts = ArmContactPeak(ctx.model, robot)
    collisions = BodyCollisions(ctx.model, robot, int(ctx.model.body(target).id))
    obstacle_names = [o.name for o in scenario.world.obstacles]
    distractors = [o.name for o in scenario.world.objects if o.name != target]

    def score(common: Mapping[str, object]) -> dict[str, object]:
        out = monitor.metrics()
        phases = driver.phases.as_list()
        out["phases"] = phases
        out["tree_status"] = driver.ticker.status.name
        out["tree_snapshot"] = driver.ticker.snapshot()
        out["grasp_events"] = mission.events.as_list()
        out["refused_objects"] = [
            {"t": round(t, 3), "kind": kind, "p_w": [round(float(x), 3) for x in p]}
            for t, kind, p in mission.tracker.rejected
        ]
        fell = bool(common.get("fell", False))
        events, stopped = mission.events.entries, legs.monitor.tripped is not None
        touch = collisions.touched(obstacle_names, distractors)
        failure = classify_failure(
            bool(out["success"]), fell, phases, events, motor_fault=stopped, obstacle_touch=touch
        )
        out["failure"] = None if failure is None else failure.value
        if touch is not None:  # a run that touched an obstacle fails, whatever it then lifted
            out["success"] = False
        out["in_fov_fraction"] = servo.in_fov_fraction()
        if ctx.people is not None and ctx.people.flight is not None:
            t0, t1 = ctx.people.flight
            during = [s.visible for s in servo.samples if t0 <= s.t <= (t1 if t1 else t0 + 1.0)]
            out["in_fov_fraction_flight"] = sum(during) / len(during) if during else None
        required = common.get("flight_required_rate")
        if isinstance(required, float):  # can the wrist's rated speed follow this flight at all
            out["flight_within_reach"] = required <= scenario.arm.ibvs.max_rate
        if mission.obstacles is not None:
            obstacles = mission.obstacles
            out["obstacle_map"] = {
                "frames": obstacles.frames,
                "occupied_cells": int(obstacles.occupied.sum()),
                "slowed_walks": obstacles.slowed_walks,
            }
        out["ibvs_frames"] = len(servo.samples)
        out["feature_err_rms"] = visible_feature_rms(servo.samples)
        out.update(contacts.metrics())
        out.update(collisions.metrics())
        out.update(legs.metrics)
        return out

    handlers: list[Handler] = [monitor, contacts, collisions]
    if ctx.recorder is not None:
        from sag_app.tasks.mission_log import MissionLog
        from sag_app.tasks.servo_signals import ServoFeed

        handlers.append(MissionLog(ctx.recorder, ServoFeed.of(servo, stack.camera), driver))
    if ctx.out_dir is not None:
        handlers.append(MissionFigures(ctx.out_dir / "mission.png", driver))
    parts = TaskParts(stack.controller, handlers=handlers, consumers=[tree], score=score)
    parts.phase = lambda: driver.phases.current
    return parts
