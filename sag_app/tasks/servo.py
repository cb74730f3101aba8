"""Visual servoing under disturbances (paper IV-A): trot in place facing the bottle, IBVS on the
wrist (or, ``arm.mode = coupled``, on all seven joints), people push the forearm.

Metrics: ``in_fov_fraction``, ``feature_err_rms``, per push ``recovery_s`` (end of the push
until ‖(x, y)‖ < 0.02 for good) and ``wrist_displacement_m`` (largest WR excursion from where it
was before the push), ``fell``. Beside the run: ``features.png`` (paper Fig. 3) and
``wrist_velocity.png`` (Fig. 4).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sag_app.control.arm import ArmController
from sag_app.sim.loop import Handler, Simulation
from sag_app.tasks.base import TaskContext, TaskParts
from sag_app.tasks.locomotion import BaseSchedule
from sag_app.tasks.plots import write_plot
from sag_app.tasks.stack import build_servo_stack

CENTRED = 0.02  # ‖(x, y)‖ below this counts as centred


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


def build(ctx: TaskContext) -> TaskParts:
    """The servo-under-disturbance task."""
    scenario, robot = ctx.scenario, ctx.robot
    stack = build_servo_stack(ctx, servo_active=True)
    arm, legs, servo = stack.arm, stack.legs, stack.servo
    schedule = BaseSchedule(scenario, ctx.refs, float(robot.q_home[2]))
    trace = WristTrace(arm)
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
            "qp_failures": legs.metrics["qp_failures"],
            "success": None,
        }
        if ctx.out_dir is not None and len(t_feat):
            write_plot(ctx.out_dir / "features.png", t_feat, {"x": e[:, 0], "y": e[:, 1]},
                       "IBVS features (normalised image plane)", windows)  # fmt: skip
            write_plot(ctx.out_dir / "wrist_velocity.png", t_wr, {"vy": v_wr[:, 1],
                       "vz": v_wr[:, 2]}, "wrist point velocity in H [m/s]", windows)  # fmt: skip
        return out

    handlers: list[Handler] = [schedule, servo, trace]
    return TaskParts(stack.controller, handlers=handlers, score=score)
