"""Locomotion controller cost per tick, part by part, and the real-time factor of trotting in place.

Usage: ``python benchmarks/bench_locomotion.py [--seconds 10]``

One lockstep run of the robot trotting in place (arm held by a joint PD + bias compensation),
timing each part of every tick, then bare ``mj_step`` on the same world with the torques
recorded in the first run replayed open loop (same contacts for the first seconds), so both figures
come from the same run on the same machine load.

Parts: ``state`` (the RobotState snapshot), ``dynamics`` (:class:`RobotDynamics` update),
``HF`` (Horizontal Frame, the tick's one yaw), then inside the locomotion controller ``gait``
(schedule and early touchdown), ``feet`` (foot poses and Jacobians), ``trunk wrench`` (references
and eqs. 3-4 + eq. 1), ``QP`` (eq. 2), ``swing`` (footholds and trajectories), ``legs`` (eq. 5) and
``loco glue`` (the rest of :meth:`LocomotionController.compute`); ``arm + ctrl`` is the bench's
own arm PD and the writes into ``data.ctrl``. The sub-parts are timed by wrapping the methods of
the controller's layers, which adds ~0.1 us per wrapped call.

Each part is reported as the mean and the median over the ticks: on a machine shared with other
jobs the mean carries the ticks in which the process was descheduled, the median does not.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from sag_app.control.horizontal_frame import HorizontalFrame
from sag_app.control.inputs import ControlInput
from sag_app.control.locomotion import LocomotionController
from sag_app.control.locomotion_params import LocomotionParams
from sag_app.control.references import BaseReference, GaitMode
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import SCENE_XML, load_robot
from sag_app.sim.snapshot import StateReader

OUTER = ("state", "dynamics", "HF", "locomotion", "arm + ctrl", "mj_step")
INNER = ("gait", "feet", "trunk wrench", "QP", "swing", "legs")
PARTS = OUTER + INNER
_COL = {part: i for i, part in enumerate(PARTS)}


def _time_calls(obj: object, method: str, part: str, tick: list[float]) -> None:
    """Replace ``obj.method`` by a wrapper that adds its wall time to ``tick[part's column]``."""
    inner: Callable[..., Any] = getattr(obj, method)
    col, clock = _COL[part], time.perf_counter

    def timed(*args: Any, **kwargs: Any) -> Any:
        start = clock()
        result = inner(*args, **kwargs)
        tick[col] += clock() - start
        return result

    setattr(obj, method, timed)


def _instrument(ctrl: LocomotionController, tick: list[float]) -> None:
    for obj, method, part in (
        (ctrl.gait, "update", "gait"),
        (ctrl.gait, "stance_with_contact", "gait"),
        (ctrl, "_read_feet", "feet"),
        (ctrl.trunk, "update_reference", "trunk wrench"),
        (ctrl.trunk, "compute_wrench", "trunk wrench"),
        (ctrl.qp, "solve", "QP"),
        (ctrl.swing, "plan", "swing"),
        (ctrl.swing, "lift_off", "swing"),
        (ctrl.legs, "compute", "legs"),
    ):
        _time_calls(obj, method, part, tick)


def closed_loop(seconds: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Trot in place.

    Returns:
        Wall seconds per tick and part (n, len(PARTS)), the applied controls (n, nu), simulated
        time [s] and the CPU time of the loop [s].
    """
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = load_robot(model)
    data = mujoco.MjData(model)
    robot.set_home(data)
    dyn, reader = RobotDynamics(robot), StateReader(robot)
    hf = HorizontalFrame(robot.pin.nv)
    ctrl = LocomotionController(robot, LocomotionParams())
    tick = [0.0] * len(PARTS)
    _instrument(ctrl, tick)
    ix = robot.index
    arm_q, arm_v = np.asarray(ix.arm_q), np.asarray(ix.arm_v)
    q_arm = robot.q_home[arm_q]
    n = round(seconds / model.opt.timestep)
    ctrls = np.zeros((n, model.nu))
    laps = np.zeros((n, len(PARTS)))
    stand, trot = BaseReference(gait=GaitMode.STAND), BaseReference(gait=GaitMode.TROT)
    clock = time.perf_counter
    cpu = time.process_time()
    for k in range(n):
        ref = trot if k >= 300 else stand
        t0 = clock()
        state = reader.read(data, data.ctrl)
        t1 = clock()
        dyn.update(state.q, state.v)
        t2 = clock()
        hf.update(dyn)
        t3 = clock()
        tau_legs = ctrl.compute(ControlInput(state, dyn, hf), ref)
        t4 = clock()
        data.ctrl[ix.leg_act.ravel()] = tau_legs.ravel()
        data.ctrl[ix.arm_act] = (
            100.0 * (q_arm - state.q[arm_q]) - 5.0 * state.v[arm_v] + dyn.h[arm_v]
        )
        data.ctrl[ix.gripper_act] = robot.ctrl_home[-2:]
        ctrls[k] = data.ctrl
        t5 = clock()
        mujoco.mj_step(model, data)
        t6 = clock()
        tick[0:6] = (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, t6 - t5)
        laps[k] = tick
        tick[6:] = [0.0] * len(INNER)
    cpu = time.process_time() - cpu
    if ctrl.qp.failures:
        print(f"warning: {ctrl.qp.failures} QP failures")
    return laps, ctrls, n * model.opt.timestep, cpu


def bare_mj_step(ctrls: np.ndarray) -> np.ndarray:
    """Wall seconds of each plain ``mj_step`` (n,) with the recorded controls replayed."""
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = load_robot(model)
    data = mujoco.MjData(model)
    robot.set_home(data)
    laps = np.zeros(len(ctrls))
    clock = time.perf_counter
    for k, row in enumerate(ctrls):
        data.ctrl[:] = row
        start = clock()
        mujoco.mj_step(model, data)
        laps[k] = clock() - start
    return laps


def _row(name: str, per_tick: np.ndarray, bare: np.ndarray) -> str:
    mean, median = per_tick.mean(), float(np.median(per_tick))
    ratios = f"{mean / bare.mean():6.2f} {median / np.median(bare):6.2f}"
    return f"  {name:<17s} {mean * 1e6:8.1f} {median * 1e6:8.1f}   {ratios}"


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    laps, ctrls, sim_time, cpu = closed_loop(args.seconds)
    bare = bare_mj_step(ctrls)
    col = laps.T
    inner = sum(col[_COL[p]] for p in INNER)
    print(f"trot in place, {sim_time:.1f} s simulated, {len(ctrls)} ticks, load {load:.2f}")
    print(f"  {'part':<17s} {'mean':>8s} {'median':>8s}   x bare (mean, median) [us/tick]")
    for part in OUTER:
        print(_row(part, col[_COL[part]], bare))
        if part == "locomotion":
            for sub in INNER:
                print(_row("  " + sub, col[_COL[sub]], bare))
            print(_row("  loco glue", col[_COL["locomotion"]] - inner, bare))
    controller = col[_COL["dynamics"]] + col[_COL["HF"]] + col[_COL["locomotion"]]
    print(_row("dyn + HF + loco", controller, bare))
    total = sum(col[_COL[p]] for p in OUTER)
    print(_row("total", total, bare))
    print(_row("bare mj_step", bare, bare))
    print(f"real-time factor, closed loop : {sim_time / total.sum():6.2f}")
    print(f"  by CPU time                 : {sim_time / cpu:6.2f}")
    print(f"real-time factor, bare mj_step: {sim_time / bare.sum():6.2f}")


if __name__ == "__main__":
    main()
