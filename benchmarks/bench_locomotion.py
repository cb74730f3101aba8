"""Locomotion controller cost per tick and the real-time factor of trotting in place.

Usage: ``python benchmarks/bench_locomotion.py [--seconds 10]``

One lockstep run of the robot trotting in place (arm held by a joint PD + bias compensation),
timing each part of the tick separately, then bare ``mj_step`` on the same world with the torques
recorded in the first run replayed open loop (same contacts for the first seconds), so both figures
come from the same run on the same machine load.
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np

from sag_app.control.locomotion import LocomotionController
from sag_app.control.locomotion_params import LocomotionParams
from sag_app.control.references import BaseReference, GaitMode
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.model import SCENE_XML, load_robot
from sag_app.sim.snapshot import StateReader

PARTS = ("state", "dynamics", "locomotion", "arm + ctrl", "mj_step")


def closed_loop(seconds: float) -> tuple[dict[str, float], np.ndarray, float, float]:
    """Trot in place.

    Returns:
        Wall seconds per part, the applied controls (n, nu), simulated time [s] and the CPU
        time of the loop [s] (unaffected by other processes taking the cores).
    """
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = load_robot(model)
    data = mujoco.MjData(model)
    robot.set_home(data)
    dyn, reader = RobotDynamics(robot), StateReader(robot)
    ctrl = LocomotionController(robot, LocomotionParams())
    ix = robot.index
    arm_q, arm_v = np.asarray(ix.arm_q), np.asarray(ix.arm_v)
    q_arm = robot.q_home[arm_q]
    n = round(seconds / model.opt.timestep)
    ctrls = np.zeros((n, model.nu))
    spent = dict.fromkeys(PARTS, 0.0)
    cpu = time.process_time()
    for k in range(n):
        ref = BaseReference(gait=GaitMode.TROT if k >= 300 else GaitMode.STAND)
        t0 = time.perf_counter()
        state = reader.read(data, data.ctrl)
        t1 = time.perf_counter()
        dyn.update(state.q, state.v)
        t2 = time.perf_counter()
        tau_legs = ctrl.compute(state, dyn, ref)
        t3 = time.perf_counter()
        data.ctrl[ix.leg_act.ravel()] = tau_legs.ravel()
        data.ctrl[ix.arm_act] = (
            100.0 * (q_arm - state.q[arm_q]) - 5.0 * state.v[arm_v] + dyn.h[arm_v]
        )
        data.ctrl[ix.gripper_act] = robot.ctrl_home[-2:]
        ctrls[k] = data.ctrl
        t4 = time.perf_counter()
        mujoco.mj_step(model, data)
        t5 = time.perf_counter()
        for part, dt in zip(PARTS, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4), strict=True):
            spent[part] += dt
    cpu = time.process_time() - cpu
    if ctrl.qp.failures:
        print(f"warning: {ctrl.qp.failures} QP failures")
    return spent, ctrls, n * model.opt.timestep, cpu


def bare_mj_step(ctrls: np.ndarray) -> float:
    """Wall seconds of plain ``mj_step`` with the recorded controls replayed."""
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = load_robot(model)
    data = mujoco.MjData(model)
    robot.set_home(data)
    start = time.perf_counter()
    for row in ctrls:
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
    return time.perf_counter() - start


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    spent, ctrls, sim_time, cpu = closed_loop(args.seconds)
    bare = bare_mj_step(ctrls)
    n = len(ctrls)
    total = sum(spent.values())
    print(f"trot in place, {sim_time:.1f} s simulated, {n} ticks, load average {load:.2f}")
    for part in PARTS:
        print(f"  {part:<12s} {spent[part] / n * 1e6:8.1f} us/tick")
    print(f"  {'total':<12s} {total / n * 1e6:8.1f} us/tick")
    print(f"real-time factor, closed loop : {sim_time / total:6.2f}")
    print(f"  by CPU time (load-free)     : {sim_time / cpu:6.2f}")
    print(f"real-time factor, bare mj_step: {sim_time / bare:6.2f}  ({bare / n * 1e6:.1f} us/tick)")
    print(f"closed loop / bare mj_step    : {total / bare:6.2f} x")


if __name__ == "__main__":
    main()
