"""The handles mission leaves receive in ``setup(mission=...)``: state, object, geometry."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from sag_app.mission.events import EventLog, GraspEvent
from sag_app.mission.geometry import SearchCircle
from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.params import MissionParams
from sag_app.mission.perception import ObjectTracker
from sag_app.mission.route import Route
from sag_app.robot.dynamics import RobotDynamics
from sag_app.robot.frames import wrap_quarter, yaw_of_quat_xyzw
from sag_app.robot.model import RobotModel
from sag_app.robot.state import RobotState
from sag_app.vision.kinds import KindShape

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ArmGeometry:
    """Fixed arm numbers in the base frame, read once from the model at home.

    Attributes:
        shoulder_b: shoulder (J2 origin) in the base frame [m] (3,).
        wrist_q: indices of J5..J7 in the configuration vector (3,).
        finger_q: indices of the finger slides (left, right) in the configuration vector (2,).
        arm_v: indices of J1..J7 in the velocity vector (7,) (is the camera still?).
        wrist_continuous: which of J5..J7 have no position limits (their angles may be
            unwound by whole turns).
    """

    shoulder_b: FloatArray
    wrist_q: NDArray[np.intp]
    finger_q: NDArray[np.intp]
    arm_v: NDArray[np.intp]
    wrist_continuous: tuple[bool, ...] = (True, False, True)

    @classmethod
    def of(cls, robot: RobotModel) -> ArmGeometry:
        """From the model at home (where a fresh :class:`RobotDynamics` is evaluated)."""
        shoulder = RobotDynamics(robot).frame_position(robot.index.frame_shoulder)
        ix = robot.index
        wrist_q = np.asarray(ix.wrist_q, dtype=np.intp)
        lo, hi = robot.pin.lowerPositionLimit[wrist_q], robot.pin.upperPositionLimit[wrist_q]
        continuous = tuple(bool(c) for c in ~(np.isfinite(lo) & np.isfinite(hi)))
        return cls(
            shoulder - robot.q_home[0:3],
            wrist_q,
            np.asarray(ix.finger_q, dtype=np.intp),
            np.asarray(ix.arm_v, dtype=np.intp),
            continuous,
        )


#: a detection this close to the image centre (|x|, |y| normalised) records a sighting
SIGHTING_CENTRE = 0.25
#: a turn in place held by the map steps away from what is in its way at this speed [m/s]
STEP_AWAY_SPEED = 0.2


@dataclass(frozen=True)
class Sighting:
    """Where the arm was when the camera last saw the object near the image centre: the
    posture a re-acquire returns to before it looks again (sensed data only: joints, camera).

    Attributes:
        t: time of the detection [s].
        q_wr: measured wrist joints J5..J7 then [rad] (3,).
        p_wr_h: measured wrist point then, in H [m] (3,).
    """

    t: float
    q_wr: FloatArray
    p_wr_h: FloatArray


@dataclass(frozen=True)
class GaitStop:
    """The legs stopped for a motor: the locomotion controller's latched torque monitor
    (:mod:`sag_app.control.torque_monitor`), robot-side state the tree senses.

    Attributes:
        joint: the leg joint whose motor fell short of its command.
        t: when the monitor latched [s].
    """

    joint: str
    t: float


@dataclass
class MissionContext:
    """What the leaves read. The tree consumer refreshes ``state``, ``camera_yaw`` and
    ``gait_stop`` every tick.

    Attributes:
        params: mission parameters.
        arm: arm geometry.
        tracker: the object estimate (fed with the camera's detections at every tree tick).
        state: the latest robot snapshot.
        p_wr_h, p_ee_h: measured wrist point and end-effector in H [m] (3,).
        events: what the tree sensed about the grasp (held, missed, dropped), for metrics.
        camera_yaw: heading of the camera's optical axis in the world [rad] (the "heading of the
            end-effector" that the base follows while walking, paper Sec. III-B).
        sighting: the arm's posture at the last well-centred detection (:meth:`note_sighting`).
        approach_losses: how many Approaches lost the object so far (:attr:`careful` after
            ``losses_to_switch``).
        approach_side: the current Approach's side, latched at its start: +1 the object on the
            left (or ahead, or behind with the wrist at A), -1 on the right.
        sight_flipped: the current Approach's wrist point is offset to the other side of the
            object's bearing, where the obstacle map leaves the camera's sight line clear
            (latched until the other side is the blocked one; reset at the Approach's start).
        obstacles: the obstacles seen in the depth images (None: not mapped); the walks keep
            the body clear of them (:meth:`clear_walk`).
        route: the last Approach walk's route (None before the first, or without a map).
        gait_stop: set once the legs have stopped for a motor that fell short (latched), None
            while the gait runs.
        motion_scale: the base's walk and turn are slowed by this factor while the wrist
            servo cannot keep up with the image (:meth:`yield_to_wrist`).
        object_width_m: the object's width measured by the last grasp pose's frames [m]
            (None before one, or without a clear silhouette): the reach's gripper opening.
        object_face_yaw_w: the yaw of its vertical faces in the world measured by the same
            frames [rad] (in ``[-pi/4, pi/4)``; None without it): a box's reach comes square
            onto a face (:meth:`face_turn`).
        kinds: the kinds of object the robot knows, by size (:mod:`sag_app.vision.kinds`),
            and ``target_kind`` the one it is told to grasp (None: no check): the grasp's
            frames must not measure another (:meth:`ComputeGraspPose.check_kind`).
        blocked_reaches: reaches halted short of the object since the last hold (the hand
            stopped on something: a mug's handle across the pads' path); each turns the next
            reach's approach (``reach_turns_deg``).
        way_yaws: the headings [rad] the robot has looked along at the floor ahead: the start's
            (its view and the front pan), then each :class:`~sag_app.mission.way.LookAtTheWay`.
        unreachable_stances: where the robot stood with the object out of the arm's reach
            (:meth:`note_unreachable`: the walk into the workspace stood short of it, or a
            reach planned beyond the stretched arm): the object's estimate then
            (world xy [m]) and the stance's side of it (the world heading object -> base
            [rad]); the Approach's route seeks its stance on another side
            (:class:`~sag_app.mission.route.Route`).
    """

    params: MissionParams
    arm: ArmGeometry
    tracker: ObjectTracker = field(default_factory=ObjectTracker)
    events: EventLog = field(default_factory=EventLog)
    state: RobotState | None = None
    camera_yaw: float = 0.0
    p_wr_h: FloatArray = field(default_factory=lambda: np.zeros(3))
    p_ee_h: FloatArray = field(default_factory=lambda: np.zeros(3))
    sighting: Sighting | None = None
    approach_losses: int = 0
    approach_side: float = 1.0
    sight_flipped: bool = False
    obstacles: ObstacleMap | None = None
    route: Route | None = None
    gait_stop: GaitStop | None = None
    motion_scale: float = 1.0
    object_width_m: float | None = None
    object_face_yaw_w: float | None = None
    kinds: tuple[KindShape, ...] = ()
    target_kind: str | None = None
    blocked_reaches: int = 0
    way_yaws: list[float] = field(default_factory=list)
    unreachable_stances: list[tuple[FloatArray, float]] = field(default_factory=list)
    _wr_cmd: FloatArray | None = None
    _wr_t: float | None = None

    def note_unreachable(self, target_xy: FloatArray) -> None:
        """The grasp is out of the arm's reach from where the base stands: log
        ``out_of_reach`` and note this side of the object (world xy [m] (2,)) in
        :attr:`unreachable_stances`."""
        target = np.asarray(target_xy, dtype=np.float64)[:2].copy()
        rel = self.base_pose()[0][:2] - target
        self.unreachable_stances.append((target, math.atan2(float(rel[1]), float(rel[0]))))
        self.events.record(self.now, GraspEvent.OUT_OF_REACH)

    def reach_turn(self) -> float:
        """The next reach's approach turn [rad] (``reach_turns_deg`` after
        :attr:`blocked_reaches` halted reaches)."""
        turns = self.params.reach_turns_deg
        return math.radians(turns[self.blocked_reaches % len(turns)])

    def face_turn(self, heading: float) -> float:
        """The turn [rad] (in ``[-pi/4, pi/4)``) that brings an approach along world heading
        ``heading`` [rad] square onto a face of a box target (the pads then close on two
        opposite faces, not on two edges: a 6 cm box taken 16 deg off its faces in the room
        sweep turned in the pads as it was lifted and fell out); 0 for another kind or without
        a measured :attr:`object_face_yaw_w`."""
        square = any(k.square for k in self.kinds if k.name == self.target_kind)
        if not square or self.object_face_yaw_w is None:
            return 0.0
        return wrap_quarter(self.object_face_yaw_w - heading)

    @property
    def careful(self) -> bool:
        """After ``losses_to_switch`` lost Approaches the robot approaches differently."""
        return self.approach_losses >= self.params.losses_to_switch

    def payload_weight_h(self) -> FloatArray:
        """The expected payload's weight as the force that holds it, in H [N] (3,): what the
        arm feeds forward at the end-effector while it carries (``ArmReference.f_ee_h``)."""
        return np.array([0.0, 0.0, 9.81 * self.params.payload_kg])

    def shape_wr(self, goal_h: FloatArray, speed: float | None = None) -> FloatArray:
        """The wrist-point reference moved towards ``goal_h`` at most ``wr_speed`` [m/s].

        Leaves ask for wrist points anywhere; the Shelbow's soft spring (eq. 6) would turn a
        jump of the reference into a fast swing of the arm (and of the camera). Rate-limiting
        the reference at the rate the tree ticks keeps every transition smooth. ``speed``
        overrides ``wr_speed`` [m/s] (slower while the camera must keep a close object in view).
        """
        if self._wr_cmd is None or self._wr_t is None:
            self._wr_cmd = self.p_wr_h.copy()
            self._wr_t = self.now
        dt = max(0.0, self.now - self._wr_t)
        self._wr_t = self.now
        step = np.asarray(goal_h, dtype=float) - self._wr_cmd
        dist = float(np.linalg.norm(step))
        # slower while the wrist cannot keep up (:meth:`yield_to_wrist`; times 1 is exact)
        limit = (self.params.wr_speed if speed is None else speed) * dt * self.motion_scale
        self._wr_cmd = self._wr_cmd + (step if dist <= limit else step * (limit / dist))
        return self._wr_cmd.copy()

    def note_sighting(self) -> None:
        """Record the arm's posture if the tracker's newest detection is OK, new and near the
        image centre (call after the tracker and ``p_wr_h`` were refreshed)."""
        det = self.tracker.latest
        if det is None or not det.visible or det.t != self.tracker.last_seen_t:
            return
        if self.sighting is not None and det.t <= self.sighting.t:
            return
        if max(abs(det.x), abs(det.y)) > SIGHTING_CENTRE:
            return
        self.sighting = Sighting(det.t, self.q_wrist(), self.p_wr_h.copy())

    def reset_wr_shaper(self) -> None:
        """Restart the wrist-point shaping from the measured wrist point at the next call."""
        self._wr_cmd = None

    def base_pitch(self) -> float:
        """Measured base pitch, positive nose down [rad] (BaseReference convention)."""
        assert self.state is not None
        x, y, z, w = self.state.base_quat_xyzw
        return math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))

    @property
    def circle(self) -> SearchCircle:
        """The wrist's search circle in H."""
        p = self.params
        centre = np.array([self.arm.shoulder_b[0], self.arm.shoulder_b[1], p.search_height])
        return SearchCircle(centre, p.search_radius, math.radians(p.search_limit_deg))

    @property
    def now(self) -> float:
        """Time of the latest snapshot [s]."""
        return 0.0 if self.state is None else self.state.t

    def base_pose(self) -> tuple[FloatArray, float]:
        """Base position in the world [m] and heading [rad]."""
        assert self.state is not None, "the tree ticked before the first snapshot"
        return self.state.base_pos, yaw_of_quat_xyzw(self.state.base_quat_xyzw)

    def camera_still(self) -> bool:
        """Is the eye-in-hand camera still, by what the robot senses (base twist, arm joint
        rates)? Below ``still_*`` of the parameters."""
        assert self.state is not None
        p, v = self.params, self.state.v
        arm = np.abs(v[self.arm.arm_v])
        return bool(
            float(np.linalg.norm(v[0:3])) < p.still_base_speed
            and float(np.linalg.norm(v[3:6])) < p.still_base_rate
            and float(arm[:4].max()) < p.still_arm_rate
            and float(arm[4:].max()) < p.still_wrist_rate
        )

    def yield_to_wrist(self, demand: float, dt: float) -> None:
        """Update :attr:`motion_scale` from the wrist servo's ``demand`` (its largest commanded
        rate over its bound in the last tree period): ``1 / demand`` beyond the bound, at least
        ``yield_to_wrist[0]``; it drops at once and recovers at ``yield_to_wrist[1]`` per
        second. The base's own motion is what the camera-motion feed-forward asks the wrist
        to cancel: slowing it leaves the wrist the rate the image needs."""
        lowest, recovery = self.params.yield_to_wrist
        goal = 1.0 if demand <= 1.0 else max(lowest, 1.0 / demand)
        if goal < self.motion_scale:
            self.motion_scale = goal
        else:
            self.motion_scale = min(goal, self.motion_scale + recovery * dt)

    def clear_walk(
        self, v_forward: float, v_lateral: float, count: bool = True, dock: bool = False
    ) -> tuple[float, float]:
        """A walk's velocity (heading frame [m/s]) slowed so as not to walk into a mapped
        obstacle (:meth:`ObstacleMap.clear_walk`; ``count`` and ``dock`` as there); as it is
        without a map."""
        if self.obstacles is None:
            return v_forward, v_lateral
        p_base, yaw = self.base_pose()
        target = self.tracker.p_w
        return self.obstacles.clear_walk(p_base[:2], yaw, v_forward, v_lateral, target, count, dock)

    def held_turn(self, heading: float) -> tuple[float, float, float] | None:
        """A turn in place to ``heading`` [rad] that would sweep the footprint over more mapped
        cells than it covers now (:meth:`ObstacleMap.clear_turn`) is held: the heading kept
        [rad] and a step at :data:`STEP_AWAY_SPEED` away from the cells in the way (heading
        frame [m/s]), as ``(heading, v_forward, v_lateral)``; None for a clear turn."""
        if self.obstacles is None:
            return None
        p_base, yaw = self.base_pose()
        target = self.tracker.p_w
        if self.obstacles.clear_turn(p_base[:2], yaw, heading, target):
            return None
        away = self.obstacles.away(p_base[:2], target)
        if away is None:
            return yaw, 0.0, 0.0
        c, s = math.cos(yaw), math.sin(yaw)
        v = STEP_AWAY_SPEED * away
        return yaw, c * v[0] + s * v[1], c * v[1] - s * v[0]

    def q_wrist(self) -> FloatArray:
        """Measured wrist joint angles J5..J7 [rad] (3,)."""
        assert self.state is not None
        return self.state.q[self.arm.wrist_q].copy()
