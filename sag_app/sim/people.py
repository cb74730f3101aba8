"""People in a scenario: they hold the bottle by a weld to a mocap hand, throw it on a ballistic
arc to each other, catch it near the hand, and let go when the robot's gripper squeezes it.

The weld is only ever between a *person's* hand and the bottle; the robot grasps by friction.
All decisions depend on sim time and state only, so runs stay deterministic.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from sag_app.robot.model import RobotModel
from sag_app.scenario import WorldParams
from sag_app.sim.contacts import all_touch
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.world import BOTTLE_GRIP_HEIGHT, grip_name

log = logging.getLogger(__name__)

GRAVITY = np.array([0.0, 0.0, -9.81])


class People(Handler):
    """Throw, catch and hand-over events of the people holding the bottle.

    Attributes:
        holder: name of the person holding the bottle now, or None.
        events: ``(t [s], what)`` in order, e.g. ``(6.0, "alice throws")``.
        flight: ``(t_release, t_catch)`` of the throw, t_catch None until caught.
    """

    def __init__(self, model: mujoco.MjModel, world: WorldParams, robot: RobotModel) -> None:
        self._world = world
        self._throw = world.throw
        eq_kind, body_kind = mujoco.mjtObj.mjOBJ_EQUALITY, mujoco.mjtObj.mjOBJ_BODY
        self._grip = {p.name: _id(model, eq_kind, grip_name(p.name)) for p in world.people}
        self._hand = {
            p.name: int(model.body_mocapid[_id(model, body_kind, f"{p.name}_hand")])
            for p in world.people
        }
        bottle = _id(model, mujoco.mjtObj.mjOBJ_BODY, "bottle")
        self._bottle = bottle
        self._bottle_qvel = int(model.jnt_dofadr[model.body_jntadr[bottle]])
        self._bottle_geoms = np.flatnonzero(model.geom_bodyid == bottle)
        self._pads = np.asarray(robot.index.pad_geoms)
        self.holder: str | None = world.bottle.held_by
        self.events: list[tuple[float, str]] = []
        self.flight: tuple[float, float | None] | None = None
        self._squeeze_since: float | None = None

    def before_step(self, sim: Simulation) -> None:
        """Fire the events that are due."""
        t = sim.time
        if self._throw.enabled and self.flight is None and t >= self._throw.t_s and self.holder:
            self._release_throw(sim.data, t)
        elif self.flight is not None and self.flight[1] is None:
            self._try_catch(sim.model, sim.data, t)
        elif self.holder is not None and self._world.handover.enabled:
            self._try_handover(sim.data, t)

    def metrics(self) -> dict[str, object]:
        """Event log and flight times for ``metrics.json``."""
        out: dict[str, object] = {"people_events": [[round(t, 3), e] for t, e in self.events]}
        if self.flight is not None:
            out["flight_s"] = None if self.flight[1] is None else self.flight[1] - self.flight[0]
        return out

    def _release_throw(self, data: mujoco.MjData, t: float) -> None:
        thrower, catcher = self.holder, self._throw.to
        assert thrower is not None
        data.eq_active[self._grip[thrower]] = 0
        target = data.mocap_pos[self._hand[catcher]] - np.array([0, 0, BOTTLE_GRIP_HEIGHT])
        flight = self._throw.flight_s
        v0 = (target - data.xpos[self._bottle] - 0.5 * GRAVITY * flight**2) / flight
        data.qvel[self._bottle_qvel : self._bottle_qvel + 3] = v0
        data.qvel[self._bottle_qvel + 3 : self._bottle_qvel + 6] = 0.0
        self.holder = None
        self.flight = (t, None)
        self._log(t, f"{thrower} throws to {catcher} at {np.linalg.norm(v0):.2f} m/s")

    def _try_catch(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        catcher = self._throw.to
        hand = self._hand[catcher]
        grip_point = data.mocap_pos[hand] - np.array([0, 0, BOTTLE_GRIP_HEIGHT])
        if np.linalg.norm(data.xpos[self._bottle] - grip_point) > self._throw.catch_radius_m:
            return
        eq = self._grip[catcher]
        rel_pos, rel_quat = _relative_pose(
            data.mocap_pos[hand],
            data.mocap_quat[hand],
            data.xpos[self._bottle],
            data.xquat[self._bottle],
        )
        model.eq_data[eq, 3:6] = rel_pos
        model.eq_data[eq, 6:10] = rel_quat
        data.eq_active[eq] = 1
        self.holder = catcher
        assert self.flight is not None
        self.flight = (self.flight[0], t)
        self._log(t, f"{catcher} catches")

    def _try_handover(self, data: mujoco.MjData, t: float) -> None:
        if not all_touch(data, self._pads, self._bottle_geoms):
            self._squeeze_since = None
            return
        if self._squeeze_since is None:
            self._squeeze_since = t
        if t - self._squeeze_since >= self._world.handover.squeeze_s:
            assert self.holder is not None
            data.eq_active[self._grip[self.holder]] = 0
            self._log(t, f"{self.holder} lets go (handover)")
            self.holder = None

    def _log(self, t: float, what: str) -> None:
        self.events.append((t, what))
        log.info("t=%.3f s: %s", t, what)


def _relative_pose(
    p_a: np.ndarray, q_a: np.ndarray, p_b: np.ndarray, q_b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pose of frame b in frame a (position, quaternion wxyz)."""
    q_a_inv = np.zeros(4)
    mujoco.mju_negQuat(q_a_inv, q_a)
    rel_pos = np.zeros(3)
    mujoco.mju_rotVecQuat(rel_pos, p_b - p_a, q_a_inv)
    rel_quat = np.zeros(4)
    mujoco.mju_mulQuat(rel_quat, q_a_inv, q_b)
    return rel_pos, rel_quat


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    found = mujoco.mj_name2id(model, kind, name)
    if found < 0:
        raise KeyError(f"{name} not in the world model")
    return int(found)
