"""People in a scenario: they hold the bottle by a weld to a mocap hand, throw it on a ballistic
arc to each other, catch it near the hand, let go when the robot's gripper squeezes it, and
take it away from its stool to hide it and put it elsewhere (``world.relocate``).

The weld is only ever between a *person's* hand and the bottle; the robot grasps by friction.
All decisions depend on sim time and state only, so runs stay deterministic.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from sag_app.robot.frames import wrap_angle
from sag_app.robot.model import RobotModel
from sag_app.robot.names import CAMERA
from sag_app.sim.contacts import TouchProbe
from sag_app.sim.loop import Handler, Simulation
from sag_app.sim.objects import BOTTLE_BODY
from sag_app.sim.params import RelocateParams, StoolParams, WorldParams
from sag_app.sim.world import BOTTLE_GRIP_HEIGHT, grip_name

_logger = logging.getLogger(__name__)

GRAVITY = np.array([0.0, 0.0, -9.81])
LIFT_OFF_M = 0.15  # a relocating hand lifts the bottle this far off the stool first
RETRACT_M = 0.25  # and moves up this far after putting it down


@dataclass
class _Leg:
    """One straight hand motion, an action on arrival, then a wait."""

    target: np.ndarray
    on_arrival: Callable[[mujoco.MjModel, mujoco.MjData, float], None] | None = None
    wait_s: float = 0.0


class Relocation:
    """The hand motions of ``world.relocate`` (see :class:`~sag_app.sim.params.RelocateParams`).

    Attributes:
        started_t: when the robot came close enough [s], or None.
        hidden: (t_start, t_end) of the time the bottle was at the hiding place, t_end None
            while it still is.
        placed_t: when the bottle was let go on the second stool [s], or None.
    """

    def __init__(self, people: People, params: RelocateParams, stool2: StoolParams) -> None:
        self._people, self.params, self._stool2 = people, params, stool2
        self._hand = people.hand_mocap(params.by)
        self._legs: list[_Leg] = []
        self._wait_until = -np.inf
        self.started_t: float | None = None
        self.hidden: tuple[float, float | None] | None = None
        self.placed_t: float | None = None

    def before_step(self, sim: Simulation, bottle_pos: np.ndarray) -> None:
        """Start when due, then move the hand one step along the current leg."""
        data, t = sim.data, sim.time
        if self.started_t is None:
            rel = bottle_pos[:2] - sim.truth.base_pos[:2]
            if float(np.hypot(rel[0], rel[1])) <= self.params.trigger_distance_m:
                self._start(bottle_pos, t)
            return
        if not self._legs or t < self._wait_until:
            return
        leg = self._legs[0]
        hand = data.mocap_pos[self._hand]
        step = self.params.hand_speed_mps * sim.dt
        gap = leg.target - hand
        dist = float(np.linalg.norm(gap))
        if dist > step:
            hand += gap * (step / dist)
            return
        hand[:] = leg.target
        if leg.on_arrival is not None:
            leg.on_arrival(sim.model, data, t)
        self._wait_until = t + leg.wait_s
        self._legs.pop(0)

    def _start(self, bottle_pos: np.ndarray, t: float) -> None:
        self.started_t = t
        grip = bottle_pos + np.array([0.0, 0.0, BOTTLE_GRIP_HEIGHT])
        path = [np.array(p, dtype=float) for p in self.params.path]
        s2 = self._stool2
        above = np.array([*s2.pos, s2.height + BOTTLE_GRIP_HEIGHT + 0.08])
        down = np.array([*s2.pos, s2.height + BOTTLE_GRIP_HEIGHT + 0.003])
        self._legs = [
            _Leg(grip, self._take),
            _Leg(grip + np.array([0.0, 0.0, LIFT_OFF_M])),
            *(_Leg(p) for p in path[:-1]),
            _Leg(path[-1], self._hide, self.params.hide_s),
            _Leg(path[-1], self._unhide),  # arrives at once, when the wait is over
            *(_Leg(p) for p in reversed(path[:-1])),
            _Leg(above),
            _Leg(down, self._put_down),
            _Leg(down + np.array([0.0, 0.0, RETRACT_M])),
        ]
        self._people.log(t, f"{self.params.by} reaches for the bottle")

    def _take(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        self._people.close_grip(model, data, self.params.by)
        self._people.log(t, f"{self.params.by} takes the bottle")

    def _hide(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        self.hidden = (t, None)
        self._people.log(t, f"{self.params.by} hides the bottle")

    def _unhide(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        if self.hidden is not None and self.hidden[1] is None:
            self.hidden = (self.hidden[0], t)

    def _put_down(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        self._people.open_grip(data, self.params.by)
        self.placed_t = t
        self._people.log(t, f"{self.params.by} puts the bottle on the second stool")


#: the largest camera rate a flight's requirement is searched up to [rad/s]: a bottle that
#: leaves the field of view before a camera can react asks for this
RATE_CAP = 100.0
RATE_TOL = 1e-3  # the requirement's resolution [rad/s]


class FlightSight:
    """Ground truth for the metrics only: how fast a camera must turn to keep the flying bottle
    in view. The line of sight camera -> bottle centre has azimuth ``a(t)`` (about the world's
    vertical) and elevation ``e(t)``. A camera centred on the bottle at the release (its image
    x axis level: the roll feature keeps it so) keeps it in view at ``t`` when its own azimuth
    is within the horizontal half field of view ``hfov`` of ``a(t)`` and its elevation within
    the vertical one ``vfov`` of ``e(t)``. A camera steered by its own images cannot start to
    turn before the first image after the release has reached its controller, ``reaction_s``
    after it (the detections' delivery latency); from then on it turns at most ``w`` about each
    axis. Whether some such camera keeps the bottle in view for the whole flight is decided
    exactly, sample by sample: the azimuths (and elevations) it can have at ``t`` are an
    interval, the last one grown by ``w`` times the time since, cut to the field of view around
    the line of sight; the flight can be followed if it never empties. ``required_rate`` is the
    least such ``w`` (found by bisection; it ignores the bottle's size). A line of sight that
    only moves one way asks for ``max_t (|a(t) - a(t0)| - hfov) / (t - t0 - reaction_s)``
    (and the like for ``e``); one that turns back (a lob rising, then falling past the
    camera) can ask for more.

    Attributes:
        required_rate: that rate [rad/s], 0 while the bottle never left the field of view,
            ``RATE_CAP`` when it left before the camera could react.
        sweep: the line of sight's turn from the release to the catch [rad].
    """

    def __init__(self, model: mujoco.MjModel, camera: int, reaction_s: float = 0.0) -> None:
        self._camera, self.reaction_s = camera, reaction_s
        fovy = np.radians(float(model.cam_fovy[camera]))
        width, height = (int(v) for v in model.cam_resolution[camera])
        self.hfov = float(np.arctan(np.tan(fovy / 2.0) * width / max(height, 1)))
        self.vfov = float(fovy / 2.0)
        self._t0 = 0.0
        self._u0 = np.zeros(3)
        self._samples: list[tuple[float, float, float]] = []  # (t, unwrapped azimuth, elevation)
        self._rate: float | None = 0.0  # None: to be computed from the samples
        self.sweep = 0.0

    def start(self, data: mujoco.MjData, bottle: np.ndarray, t: float) -> None:
        """At the release: the line of sight then."""
        self._t0, self._u0 = t, self._unit(data, bottle)
        self._samples = [(t, *_azimuth_elevation(self._u0))]
        self._rate, self.sweep = 0.0, 0.0

    def update(self, data: mujoco.MjData, bottle: np.ndarray, t: float) -> None:
        """One step of the flight."""
        u = self._unit(data, bottle)
        self.sweep = float(np.arccos(float(np.clip(self._u0 @ u, -1.0, 1.0))))
        azimuth, elevation = _azimuth_elevation(u)
        last = self._samples[-1][1]
        self._samples.append((t, last + wrap_angle(azimuth - last), elevation))
        self._rate = None

    @property
    def required_rate(self) -> float:
        """The least camera rate that keeps this flight in view [rad/s] (class doc)."""
        if self._rate is None:
            self._rate = self._least_rate()
        return self._rate

    def _least_rate(self) -> float:
        samples = np.array(self._samples)
        if self._follows(samples, 0.0):
            return 0.0
        if not self._follows(samples, RATE_CAP):
            return RATE_CAP
        lo, hi = 0.0, RATE_CAP
        while hi - lo > RATE_TOL:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if self._follows(samples, mid) else (mid, hi)
        return hi

    def _follows(self, samples: np.ndarray, rate: float) -> bool:
        """Some camera turning at most ``rate`` about each axis keeps every sample in view."""
        t = samples[:, 0]
        moving = np.maximum(t - (self._t0 + self.reaction_s), 0.0)  # time it may have turned
        reach = rate * np.diff(moving)
        for column, half in ((1, self.hfov), (2, self.vfov)):
            angle = samples[:, column].tolist()
            lo = hi = angle[0]
            for k, grow in enumerate(reach.tolist(), start=1):
                lo, hi = max(lo - grow, angle[k] - half), min(hi + grow, angle[k] + half)
                if lo > hi:
                    return False
        return True

    def _unit(self, data: mujoco.MjData, bottle: np.ndarray) -> np.ndarray:
        r = bottle - data.cam_xpos[self._camera]
        return r / max(float(np.linalg.norm(r)), 1e-9)


def _azimuth_elevation(u: np.ndarray) -> tuple[float, float]:
    """Azimuth about the world's vertical and elevation of the unit vector ``u`` [rad]."""
    return math.atan2(u[1], u[0]), math.atan2(u[2], math.hypot(u[0], u[1]))


class People(Handler):
    """Throw, catch and hand-over events of the people holding the bottle.

    Attributes:
        holder: name of the person holding the bottle now, or None.
        events: ``(t [s], what)`` in order, e.g. ``(6.0, "alice throws")``.
        flight: ``(t_release, t_catch)`` of the throw, t_catch None until caught.
        sight: the flight's required camera rate (ground truth, metrics only), for a camera
            that reacts ``reaction_s`` after the release (:class:`FlightSight`).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        world: WorldParams,
        robot: RobotModel,
        reaction_s: float = 0.0,
    ) -> None:
        self._world = world
        self._throw = world.throw
        eq_kind, body_kind = mujoco.mjtObj.mjOBJ_EQUALITY, mujoco.mjtObj.mjOBJ_BODY
        self._grip = {p.name: _id(model, eq_kind, grip_name(p.name)) for p in world.people}
        self._hand = {
            p.name: int(model.body_mocapid[_id(model, body_kind, f"{p.name}_hand")])
            for p in world.people
        }
        bottle = _id(model, mujoco.mjtObj.mjOBJ_BODY, BOTTLE_BODY)
        self._bottle = bottle
        self._bottle_qvel = int(model.jnt_dofadr[model.body_jntadr[bottle]])
        bottle_geoms = np.flatnonzero(model.geom_bodyid == bottle)
        self._squeezed = TouchProbe(model, np.asarray(robot.index.pad_geoms), bottle_geoms)
        self.holder: str | None = world.bottle.held_by
        self.events: list[tuple[float, str]] = []
        self.flight: tuple[float, float | None] | None = None
        self._squeeze_since: float | None = None
        self._centre = _id(model, mujoco.mjtObj.mjOBJ_SITE, "bottle_centre")
        camera = _id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
        self.sight = FlightSight(model, camera, reaction_s)
        self.relocation: Relocation | None = None
        if world.relocate.enabled:
            self.relocation = Relocation(self, world.relocate, world.second_stool)

    def before_step(self, sim: Simulation) -> None:
        """Fire the events that are due."""
        t = sim.time
        if self._throw.enabled and self.flight is None and t >= self._throw.t_s and self.holder:
            self._release_throw(sim.data, t)
        elif self.flight is not None and self.flight[1] is None:
            self.sight.update(sim.data, sim.data.site_xpos[self._centre], t)
            self._try_catch(sim.model, sim.data, t)
        elif self.holder is not None and self._world.handover.enabled:
            self._try_handover(sim, t)
        if self.relocation is not None:
            self.relocation.before_step(sim, sim.data.xpos[self._bottle])

    def hand_mocap(self, person: str) -> int:
        """Mocap index of the person's hand."""
        return self._hand[person]

    def close_grip(self, model: mujoco.MjModel, data: mujoco.MjData, person: str) -> None:
        """The person holds the bottle (weld) where it is relative to the hand now."""
        hand = self._hand[person]
        eq = self._grip[person]
        rel_pos, rel_quat = _relative_pose(
            data.mocap_pos[hand],
            data.mocap_quat[hand],
            data.xpos[self._bottle],
            data.xquat[self._bottle],
        )
        model.eq_data[eq, 3:6] = rel_pos
        model.eq_data[eq, 6:10] = rel_quat
        data.eq_active[eq] = 1
        self.holder = person

    def open_grip(self, data: mujoco.MjData, person: str) -> None:
        """The person lets go."""
        data.eq_active[self._grip[person]] = 0
        if self.holder == person:
            self.holder = None

    def metrics(self) -> dict[str, object]:
        """Event log and flight times for ``metrics.json``."""
        out: dict[str, object] = {"people_events": [[round(t, 3), e] for t, e in self.events]}
        if self.flight is not None:
            out["flight_s"] = None if self.flight[1] is None else self.flight[1] - self.flight[0]
            out["flight_sweep_deg"] = round(float(np.degrees(self.sight.sweep)), 2)
            out["flight_required_rate"] = round(self.sight.required_rate, 3)
        if self.relocation is not None:
            r = self.relocation
            out["relocate_start_s"] = r.started_t
            out["hidden_s"] = list(r.hidden) if r.hidden is not None else None
            out["placed_s"] = r.placed_t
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
        self.sight.start(data, data.site_xpos[self._centre], t)
        self.log(t, f"{thrower} throws to {catcher} at {np.linalg.norm(v0):.2f} m/s")

    def _try_catch(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        catcher = self._throw.to
        grip_point = data.mocap_pos[self._hand[catcher]] - np.array([0, 0, BOTTLE_GRIP_HEIGHT])
        if np.linalg.norm(data.xpos[self._bottle] - grip_point) > self._throw.catch_radius_m:
            return
        self.close_grip(model, data, catcher)
        assert self.flight is not None
        self.flight = (self.flight[0], t)
        self.log(t, f"{catcher} catches")

    def _try_handover(self, sim: Simulation, t: float) -> None:
        if not self._squeezed.touches(sim.contact_pairs):
            self._squeeze_since = None
            return
        if self._squeeze_since is None:
            self._squeeze_since = t
        if t - self._squeeze_since >= self._world.handover.squeeze_s:
            assert self.holder is not None
            self.log(t, f"{self.holder} lets go (handover)")
            self.open_grip(sim.data, self.holder)

    def log(self, t: float, what: str) -> None:
        """Record an event."""
        self.events.append((t, what))
        _logger.info("t=%.3f s: %s", t, what)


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
