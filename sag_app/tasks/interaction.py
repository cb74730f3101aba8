"""Interaction metrics of the ablation: how hard the arm is where a person pushes it,
and how hard it hits the world.

Ground truth for metrics only (the controllers never read these):

* :class:`PushedPoints` samples, every 10 ms, the centre of mass of each pushed body (where
  MuJoCo applies ``xfrc_applied``) in the Horizontal Frame of the trunk (origin at the trunk,
  axes its heading), so the trot's sway of the whole robot does not count as displacement.
* :func:`apparent_stiffness` turns a push window into ``|F| / d`` [N/m]: ``d`` is the pushed
  point's displacement along the force, the mean over the last :data:`HOLD_S` of the push
  minus the mean over the :data:`BEFORE_S` before it (the trot's oscillation averages out).
* :class:`ArmContactPeak` keeps the largest normal force of a contact between an arm or
  gripper geom and anything that is not the robot (floor, stool, bottle, people), except the
  finger pads' contacts, whose squeeze is the commanded grasp.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import chain

import mujoco
import numpy as np
from numpy.typing import NDArray

from sag_app.robot.model import RobotModel
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.params import ForceWindow

FloatArray = NDArray[np.float64]

SAMPLE_PERIOD_S = 0.01  # pushed-point sampling period [s]
HOLD_S = 0.25  # the displacement is averaged over the last this long of the push [s]
BEFORE_S = 0.5  # and referred to the mean over this long before it [s]


def subtree(model: mujoco.MjModel, root: int) -> NDArray[np.bool_]:
    """Which bodies are ``root`` or below it (bodies are numbered parents first)."""
    inside = np.zeros(model.nbody, dtype=bool)
    inside[root] = True
    for body in range(root + 1, model.nbody):
        inside[body] = inside[model.body_parentid[body]]
    return inside


def _trunk_frame(data: mujoco.MjData, trunk: int) -> tuple[FloatArray, FloatArray]:
    """Trunk position and its heading as a rotation about z (world from frame)."""
    xmat = data.xmat[trunk]
    yaw = float(np.arctan2(xmat[3], xmat[0]))
    c, s = np.cos(yaw), np.sin(yaw)
    return data.xpos[trunk], np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class PushedPoints(Handler):
    """Every :data:`SAMPLE_PERIOD_S`, the pushed bodies' centres of mass in the trunk's
    heading frame, and the heading frame itself (to express ``frame = "world"`` forces)."""

    def __init__(self, model: mujoco.MjModel, robot: RobotModel, windows: Sequence[ForceWindow]):
        self.bodies = sorted({int(model.body(w.body).id) for w in windows})
        self._trunk = robot.index.trunk_body
        self.t: list[float] = []
        self.p: dict[int, list[FloatArray]] = {b: [] for b in self.bodies}
        self.rot: list[FloatArray] = []
        self._every = 10

    def open(self, sim: Simulation) -> None:
        """The sampling period in ticks."""
        self._every = max(1, round(SAMPLE_PERIOD_S / sim.dt))

    def after_step(self, sim: Simulation) -> None:
        """Sample."""
        if not self.bodies or sim.tick % self._every:
            return
        origin, rot = _trunk_frame(sim.data, self._trunk)
        self.t.append(sim.time)
        self.rot.append(rot)
        for body in self.bodies:
            self.p[body].append(rot.T @ (sim.data.xipos[body] - origin))


def apparent_stiffness(
    model: mujoco.MjModel, windows: Sequence[ForceWindow], points: PushedPoints
) -> tuple[list[float | None], list[float | None]]:
    """Per push window (in the scenario's order): the displacement of the pushed point along
    the force [m] and ``|F| / d`` [N/m] (None when the run did not cover the window or the
    point did not yield along the force)."""
    t = np.array(points.t)
    disp: list[float | None] = []
    stiff: list[float | None] = []
    for w in windows:
        force = np.asarray(w.force_n, dtype=float)
        t0, t1 = w.t_start_s, w.t_start_s + w.duration_s
        before = (t >= t0 - BEFORE_S) & (t < t0)
        late = (t >= t1 - HOLD_S) & (t < t1)
        magnitude = float(np.linalg.norm(force))
        if not before.any() or not late.any() or magnitude == 0.0:
            disp.append(None)
            stiff.append(None)
            continue
        p = np.array(points.p[int(model.body(w.body).id)])
        direction = force / magnitude
        if w.frame == "world":  # the force is fixed in the world: its axis in the heading frame
            direction = points.rot[int(np.flatnonzero(before)[-1])].T @ direction
        d = float((p[late].mean(axis=0) - p[before].mean(axis=0)) @ direction)
        disp.append(d)
        stiff.append(magnitude / d if d > 1e-6 else None)
    return disp, stiff


class ArmContactPeak(Handler):
    """The largest normal force [N] of an arm-world contact, and when it happened.

    Args:
        model: the world model.
        robot: the robot (its trunk is the root of its bodies, the arm starts at the arm base).
    """

    def __init__(self, model: mujoco.MjModel, robot: RobotModel) -> None:
        ix = robot.index
        body = model.geom_bodyid
        arm = subtree(model, ix.arm_base_body)[body]
        arm[np.asarray(ix.pad_geoms)] = False
        world = ~subtree(model, ix.trunk_body)[body]
        self._pair = np.zeros((model.ngeom, model.ngeom), dtype=bool)
        self._pair[np.ix_(arm, world)] = True
        self._pair |= self._pair.T
        self._ngeom = model.ngeom
        self._pairs = set(np.flatnonzero(self._pair).tolist())  # flat g0 * ngeom + g1
        self._arm = frozenset(np.flatnonzero(arm).tolist())  # one of these is in every pair
        self._force = np.zeros(6)
        self.peak_n = 0.0
        self.peak_t: float | None = None

    def after_step(self, sim: Simulation) -> None:
        """Check this tick's contacts (a table lookup; forces only for arm-world pairs)."""
        contacts = sim.contact_pairs
        if self._arm.isdisjoint(chain.from_iterable(contacts)):
            return  # no arm geom in any contact (most ticks): no arm-world pair either
        pairs, ng = self._pairs, self._ngeom
        for i, (g0, g1) in enumerate(contacts):
            if g0 * ng + g1 not in pairs:  # a set lookup on Python ints: a few contacts a tick
                continue
            mujoco.mj_contactForce(sim.model, sim.data, i, self._force)
            if abs(self._force[0]) > self.peak_n:
                self.peak_n, self.peak_t = abs(float(self._force[0])), sim.time

    def metrics(self) -> dict[str, object]:
        """``peak_contact_force_n`` [N] and ``peak_contact_t_s`` [s] (None: no contact)."""
        return {"peak_contact_force_n": self.peak_n, "peak_contact_t_s": self.peak_t}


#: the gripper's bodies are named so (models/robot.xml): the hand, for ``wrong_object``
HAND_PREFIX = "gripper"


class BodyCollisions(Handler):
    """Contacts of any robot body with the world's things (stools, people, props): not the
    floor (bodies of the world body's own geoms) and not the target object (which the hand
    and, falling, anything may touch). Ground truth, for metrics only.

    Args:
        model: the world model.
        robot: the robot (its trunk is the root of its bodies).
        target_body: the target object's body id, or -1.
    """

    def __init__(self, model: mujoco.MjModel, robot: RobotModel, target_body: int) -> None:
        body = model.geom_bodyid
        robot_geom = subtree(model, robot.index.trunk_body)[body]
        thing = ~robot_geom & (body != 0) & (body != target_body)
        self._things = frozenset(np.flatnonzero(thing).tolist())
        self._robot = robot_geom
        self._body = body
        self._model = model
        self.first_s: float | None = None
        self.ticks = 0
        self.dt = model.opt.timestep
        #: (robot body, thing body) ids -> first contact [s]; named in :meth:`metrics`
        self.pairs: dict[tuple[int, int], float] = {}

    def after_step(self, sim: Simulation) -> None:
        """Note this tick's robot-thing contacts (a set test on most ticks)."""
        contacts = sim.contact_pairs
        if self._things.isdisjoint(chain.from_iterable(contacts)):
            return
        touching = False
        for g0, g1 in contacts:
            thing = g1 if g0 not in self._things else g0
            other = g0 if thing == g1 else g1
            if thing not in self._things or not self._robot[other]:
                continue
            touching = True
            self.pairs.setdefault((int(self._body[other]), int(self._body[thing])), sim.time)
        if touching:
            self.ticks += 1
            if self.first_s is None:
                self.first_s = sim.time

    def _name(self, body: int) -> str:
        return mujoco.mj_id2name(self._model, mujoco.mjtObj.mjOBJ_BODY, body) or str(body)

    def touched(self, obstacles: Sequence[str], distractors: Sequence[str]) -> str | None:
        """What the robot touched of the named world bodies: ``"distractor"`` when the hand
        (the gripper's bodies) touched one of the ``distractors`` (objects other than the
        target), else ``"obstacle"`` when any robot body touched one of the ``obstacles``
        (the target's own support among them) or a distractor; None if none did."""
        named, wrong = set(obstacles) | set(distractors), set(distractors)
        hits = [
            (self._name(robot), self._name(thing))
            for robot, thing in self.pairs
            if self._name(thing) in named
        ]
        if not hits:
            return None
        if any(r.startswith(HAND_PREFIX) and t in wrong for r, t in hits):
            return "distractor"
        return "obstacle"

    def metrics(self) -> dict[str, object]:
        """``collided_s``: the first robot-thing contact [s] (None: none); ``collision_s``:
        how long the robot touched things in all [s]; ``collisions``: each pair's first time."""
        return {
            "collided_s": self.first_s,
            "collision_s": round(self.ticks * self.dt, 6),
            "collisions": {
                f"{self._name(robot)} | {self._name(thing)}": t
                for (robot, thing), t in sorted(self.pairs.items(), key=lambda kv: kv[1])
            },
        }
