"""Visual servoing under disturbances (paper IV-A): trot in place facing the bottle, IBVS on the
wrist (or, ``arm.mode = coupled``, on all seven joints), people push the forearm.

With ``servo_walk.enabled`` the base walks towards the object meanwhile, its heading following
the camera (the Approach of Sec. III-B under the IV-A disturbances).

Metrics: ``in_fov_fraction``, ``feature_err_rms``, per push ``recovery_s`` (end of the push
until ‖(x, y)‖ < 0.02 for good) and ``wrist_displacement_m`` (largest WR excursion from where it
was before the push), ``push_point_displacement_m`` and ``push_stiffness_n_per_m`` (the
pushed point's yield along the force and ``|F| / d``), ``peak_contact_force_n`` (arm against
the world), ``fell``; when walking ``walked_m``, ``final_distance_m`` and
``time_to_reach_s``. ``success``: no fall, the object in view ≥ 90 % of the frames, every push
recovered and, when walking, the stop distance reached. Beside the run: ``features.png`` (paper
Fig. 3) and ``wrist_velocity.png`` (Fig. 4).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np
import pinocchio as pin

from sag_app.control.arm import ArmController
from sag_app.control.references import GaitMode, References, WristMode
from sag_app.mission.context import ArmGeometry
from sag_app.mission.geometry import approach_speed, shoulder_distance
from sag_app.mission.perception import ObjectTracker
from sag_app.robot.frames import camera_yaw, h_to_world, world_to_h, yaw_of_quat_xyzw
from sag_app.robot.model import RobotModel
from sag_app.robot.state import RobotState
from sag_app.scenario import Scenario
from sag_app.sim.camera import CameraSensor
from sag_app.sim.loop import Handler, Simulation
from sag_app.tasks.base import TaskContext, TaskParts
from sag_app.tasks.interaction import ArmContactPeak, PushedPoints, apparent_stiffness
from sag_app.tasks.locomotion_task import BaseSchedule
from sag_app.tasks.plots import write_plot
from sag_app.tasks.stack import build_servo_stack

CENTRED = 0.02  # ‖(x, y)‖ below this counts as centred
MIN_IN_FOV = 0.9  # success: the object in view in at least this fraction of the frames
WALK_PERIOD_S = 0.02  # the walk command is refreshed at the tree's rate


class WristTrace(Handler):
    """Records WR position and velocity in H every 10 ms."""

    def __init__(self, arm: ArmController) -> None:
        self.arm = arm
        self.t: list[float] = []
        self.p: list[np.ndarray] = []
        self.v: list[np.ndarray] = []

    def after_step(self, sim: Simulation) -> None:
        """Sample."""
        if sim.tick % 10 == 0:
            self.t.append(sim.time)
            self.p.append(self.arm.p_wr_h.copy())
            self.v.append(self.arm.v_wr_h.copy())


class ServoSchedule(Handler):
    """The servo task's one writer of references: base schedule, walk and wrist mode.

    The base follows the scenario's ``base_schedule``. The wrist servos on the object from the
    start (IBVS), or, with a ``look_ahead_m``, first looks at that point ahead (LOOK) and
    switches to IBVS at the first OK detection. With ``servo_walk.enabled``, from ``start_s``
    on and once the object has been seen, the base trots towards it, its heading along the
    camera's optical axis, and stops (trots in place) once the object is ``stop_distance_m``
    from the shoulder. The object position is the depth camera's estimate (the last OK
    detections, filtered); the distance is horizontal, in the Horizontal Frame; the speed law is
    the Approach's.
    """

    def __init__(
        self, robot: RobotModel, scenario: Scenario, refs: References, camera: CameraSensor
    ) -> None:
        self.robot, self.params, self.refs, self.camera = robot, scenario.servo_walk, refs, camera
        self.base = BaseSchedule(scenario, refs, float(robot.q_home[2]))
        self.walking = self.params.enabled
        self.looks_first = self.walking and self.params.look_ahead_m > 0.0
        self.shoulder_b = ArmGeometry.of(robot).shoulder_b
        self.tracker = ObjectTracker()
        self._data = robot.pin.createData()  # frame poses for the camera heading
        self._next_t = self.params.start_s
        self.start_pos: np.ndarray | None = None
        self.last_pos: np.ndarray | None = None
        self.distance: float | None = None  # last shoulder-object distance [m]
        self.reached_t: float | None = None
        self.acquired_t: float | None = None  # first OK detection [s]

    def open(self, sim: Simulation) -> None:
        """The base schedule's first entries; the wrist servos, or looks ahead first."""
        self.base.open(sim)
        arm = self.refs.arm
        if not self.looks_first:
            self.refs.arm = replace(arm, wrist_mode=WristMode.IBVS)
            return
        state = sim.state
        ahead = np.array([self.params.look_ahead_m, 0.0, 0.0])
        target = h_to_world(ahead, state.base_pos, yaw_of_quat_xyzw(state.base_quat_xyzw))
        target[2] = self.params.look_height_m
        self.refs.arm = replace(arm, wrist_mode=WristMode.LOOK, look_w=target)

    def after_step(self, sim: Simulation) -> None:
        """Base schedule; the first detection; the walk command every WALK_PERIOD_S."""
        self.base.after_step(sim)
        det = self.camera.latest_detection
        if det is not None:
            self.tracker.update(det)
            if self.acquired_t is None and self.tracker.p_w is not None:
                self.acquired_t = det.t
                if self.looks_first:
                    self.refs.arm = replace(self.refs.arm, wrist_mode=WristMode.IBVS)
        if not self.walking or sim.time + 1e-9 < self._next_t:
            return
        self._next_t += WALK_PERIOD_S
        self._walk(sim.state, sim.time)

    def _walk(self, state: RobotState, t: float) -> None:
        self.last_pos = state.base_pos.copy()
        if self.start_pos is None:
            self.start_pos = self.last_pos
        if self.tracker.p_w is None or self.reached_t is not None:
            return  # nothing seen yet: keep the current command
        yaw = yaw_of_quat_xyzw(state.base_quat_xyzw)
        p_obj = world_to_h(self.tracker.p_w, state.base_pos, yaw)
        self.distance = shoulder_distance(p_obj, self.shoulder_b)
        remaining = self.distance - self.params.stop_distance_m
        base = self.refs.base
        if remaining <= 0.0:
            self.reached_t = t
            self.refs.base = replace(base, gait=GaitMode.TROT, v_forward=0.0, v_lateral=0.0)
            return
        speed = approach_speed(remaining, self.params.speed_mps)
        pin.framesForwardKinematics(self.robot.pin, self._data, state.q)
        heading = camera_yaw(self._data.oMf[self.robot.index.frame_camera].rotation)
        self.refs.base = replace(base, gait=GaitMode.TROT, v_forward=speed, v_lateral=0.0,
                                 heading=heading)  # fmt: skip

    def metrics(self) -> dict[str, object]:
        """Distance walked, final distance to the object, time the stop distance was reached."""
        if not self.walking:
            return {}
        walked = None
        if self.start_pos is not None and self.last_pos is not None:
            walked = float(np.linalg.norm(self.last_pos[:2] - self.start_pos[:2]))
        return {
            "walked_m": walked,
            "final_distance_m": self.distance,
            "time_to_acquire_s": self.acquired_t,
            "time_to_reach_s": self.reached_t,
        }


def push_metrics(
    windows: list[tuple[float, float]],
    t_feat: np.ndarray,
    err: np.ndarray,
    t_wr: np.ndarray,
    p_wr: np.ndarray,
    t_end: float,
) -> tuple[list[float | None], list[float | None]]:
    """Recovery time and wrist displacement of each push (windows sorted by start); None for a
    push the run did not reach (or, for recovery, one never re-centred before the next)."""
    recovery: list[float | None] = []
    displacement: list[float | None] = []
    for k, (t0, t1) in enumerate(windows):
        t_next = windows[k + 1][0] if k + 1 < len(windows) else t_end
        after = (t_feat >= t1) & (t_feat < t_next)
        bad = np.flatnonzero(after & ~(err < CENTRED))
        if not after.any():
            recovery.append(None)
        elif bad.size == 0:
            recovery.append(0.0)
        elif bad[-1] + 1 < len(t_feat) and t_feat[bad[-1] + 1] < t_next:
            recovery.append(float(t_feat[bad[-1] + 1] - t1))
        else:
            recovery.append(None)  # never re-centred before the next push
        before = np.flatnonzero(t_wr < t0)
        ref = p_wr[before[-1]] if before.size else p_wr[0]
        during = (t_wr >= t0) & (t_wr < min(t_next, t1 + 1.5))
        moved = np.linalg.norm(p_wr[during] - ref, axis=1)
        displacement.append(float(moved.max()) if moved.size else None)
    return recovery, displacement


def push_point_metrics(ctx: TaskContext, pushed: PushedPoints) -> dict[str, object]:
    """Per push (the scenario's order): ``push_point_displacement_m``, the pushed point's
    displacement along the force, and ``push_stiffness_n_per_m``, the arm's apparent stiffness
    there, ``|F| / d`` (:func:`~sag_app.tasks.interaction.apparent_stiffness`)."""
    disp, stiff = apparent_stiffness(ctx.model, ctx.scenario.disturbances, pushed)
    return {"push_point_displacement_m": disp, "push_stiffness_n_per_m": stiff}


def build(ctx: TaskContext) -> TaskParts:
    """The servo-under-disturbance task."""
    scenario, robot = ctx.scenario, ctx.robot
    stack = build_servo_stack(ctx)
    arm, legs, servo = stack.arm, stack.legs, stack.servo
    schedule = ServoSchedule(robot, scenario, ctx.refs, stack.camera)
    trace = WristTrace(arm)
    pushed = PushedPoints(ctx.model, robot, scenario.disturbances)
    contacts = ArmContactPeak(ctx.model, robot)
    windows = sorted((w.t_start_s, w.t_start_s + w.duration_s) for w in scenario.disturbances)

    def score(common: Mapping[str, object]) -> dict[str, object]:
        samples = servo.samples
        t_feat = np.array([s.t for s in samples])
        e = np.array([s.e for s in samples]).reshape(-1, 3)
        err = np.hypot(e[:, 0], e[:, 1]) if len(e) else np.zeros(0)
        t_wr, p_wr, v_wr = np.array(trace.t), np.array(trace.p), np.array(trace.v)
        t_end = float(common.get("sim_time_s", 0.0))  # type: ignore[arg-type]
        recovery, displacement = push_metrics(windows, t_feat, err, t_wr, p_wr, t_end)
        finite = err[np.isfinite(err)]
        out: dict[str, object] = {
            "arm_mode": scenario.arm.mode.value,
            "in_fov_fraction": servo.in_fov_fraction(),
            "feature_err_rms": float(np.sqrt(np.mean(finite**2))) if finite.size else None,
            "recovery_s": recovery,
            "wrist_displacement_m": displacement,
            "push_force_n": [list(w.force_n) for w in scenario.disturbances],
            **push_point_metrics(ctx, pushed),
            **contacts.metrics(),
            **legs.metrics,
        }
        out.update(schedule.metrics())
        out["success"] = bool(
            not common.get("fell")
            and out["in_fov_fraction"] >= MIN_IN_FOV  # type: ignore[operator]
            and all(r is not None for r in recovery)
            and (not schedule.walking or schedule.reached_t is not None)
        )
        if ctx.out_dir is not None and len(t_feat):
            write_plot(ctx.out_dir / "features.png", t_feat, {"x": e[:, 0], "y": e[:, 1]},
                       "IBVS features (normalised image plane)", windows)  # fmt: skip
            write_plot(ctx.out_dir / "wrist_velocity.png", t_wr, {"vy": v_wr[:, 1],
                       "vz": v_wr[:, 2]}, "wrist point velocity in H [m/s]", windows)  # fmt: skip
        return out

    handlers: list[Handler] = [schedule, trace, pushed, contacts]
    if ctx.recorder is not None:
        from sag_app.tasks.servo_signals import ServoFeed, ServoSignals

        handlers.append(ServoSignals(ctx.recorder, ServoFeed.of(servo, stack.camera), windows))
    return TaskParts(stack.controller, handlers=handlers, score=score)
