"""The ``standing`` keyframe of ``models/robot.xml``: the robot at rest on a flat floor.

Every run starts from it, as a robot's experiment starts with the robot already standing. The
``home`` keyframe is the posture the controllers refer to (trunk at 0.5 m, legs
``(0, 0.9, -1.8)``), with the feet 6 mm above the floor: dropped from it, the legs move and the
feet slide ~5 mm while they load, which leg odometry takes for the trunk moving.

:func:`settle` computes the standing state: the ``stand`` scenario run from ``home`` for
``seconds``, then the trunk moved back over the origin (the posture and height kept).
``python -m sag_app.robot.standing`` prints it as the keyframe's ``qpos``; the keyframe is
that print, and ``tests/test_standing.py`` checks that it still is.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from sag_app.app import RunOptions, assemble
from sag_app.scenario import load_scenario

__all__ = ["settle"]

SETTLE_S = 2.0  # the stand holds still (|qvel| ~1e-3) well before this [s]


def settle(seconds: float = SETTLE_S) -> NDArray[np.float64]:
    """The robot's ``qpos`` (MuJoCo order, the robot's entries only) after ``seconds`` of
    ``stand`` from ``home``, its trunk at ``x = y = 0``."""
    scenario = load_scenario("stand", [f"sim.duration_s={seconds}"])
    with tempfile.TemporaryDirectory() as tmp:
        run = assemble(scenario, RunOptions(Path(tmp), record=False))
        sim, robot = run.sim, run.sim.robot
        robot.set_home(sim.data)  # the drop the keyframe spares every run
        sim.open()
        try:
            for _ in range(round(seconds / sim.dt)):
                sim.step()
            a, joints = robot.index.root_qpos, np.asarray(robot.index.joint_qpos)
            qpos = np.concatenate([sim.data.qpos[a : a + 7], sim.data.qpos[joints]])
        finally:
            sim.close()
    qpos[0:2] = 0.0
    return qpos


def keyframe_qpos(qpos: NDArray[np.float64]) -> str:
    """``qpos`` as the keyframe's attribute: base, legs and arm on lines, 6 decimals."""
    rows = [qpos[0:7], *np.split(qpos[7:19], 4), qpos[19:26], qpos[26:]]
    return "\n".join(" ".join(_decimal(v) for v in row) for row in rows)


def _decimal(value: float) -> str:
    """``value`` to 6 decimals without trailing zeros (``-0`` as ``0``)."""
    text = f"{round(float(value), 6) + 0.0:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


if __name__ == "__main__":
    print(keyframe_qpos(settle()))
