"""Approach (paper Sec. III-B): see the object, put the wrist on the line to it, align the base,
walk until the object is ``distance_m`` from the shoulder. IBVS keeps the object in view."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from sag_app.control.references import WristMode
from sag_app.mission.geometry import approach_speed, shoulder_distance
from sag_app.mission.leaf import MissionLeaf
from sag_app.mission.route import Route
from sag_app.mission.sensed import circle_offset_deg, front_side
from sag_app.robot.frames import h_to_world, world_to_h, wrap_angle
from sag_app.tree.ports import BlackboardRef, read_port

SETTLE_S = 0.4  # a condition must hold this long [s]
#: the heading reference leads the base by at most this much [rad], so that the trunk's
#: shortest-way heading tracking turns through the Approach's side
MAX_HEADING_STEP = 1.0
#: a turn is stalled when its heading error shrinks by less than STALL_PROGRESS [rad] in STALL_S
STALL_S, STALL_PROGRESS = 3.0, math.radians(3.0)
#: a stalled turn backs off at this speed [m/s] for this long [s] before turning again
BACK_OFF_SPEED, BACK_OFF_S = 0.2, 2.0
#: half-width of the strip along the camera's sight line that must be clear of mapped obstacles
#: [m]: the camera sits up to this far from the wrist point the line is drawn from
SIGHT_RADIUS_M = 0.10
#: the walk ends this short of its distance [m] when the map's guard stands it (the Grasp
#: walks the object into the workspace from there)
BLOCKED_SLACK_M = 0.2


class ObjectDetected(MissionLeaf):
    """Condition: the object was seen within ``seen_max_age_s`` + ``grace_msec``; writes its
    world position [m] (3,) to ``target``."""

    def __init__(self, name: str, target: BlackboardRef, grace_msec: int = 0) -> None:
        super().__init__(name)
        self.target = target
        self._since: float | None = None  # start of the current settle interval (held_for)
        self.grace_s = grace_msec / 1000.0

    def update(self) -> Status:
        """SUCCESS and publish the estimate, or FAILURE."""
        ctx = self.ctx
        if not ctx.tracker.seen_within(ctx.now, ctx.params.seen_max_age_s + self.grace_s):
            return Status.FAILURE
        assert ctx.tracker.p_w is not None
        self.target.set(ctx.tracker.p_w.copy())
        return Status.SUCCESS


class TargetLeaf(MissionLeaf):
    """A leaf that acts on the object position of its ``target`` port."""

    def __init__(self, name: str, target: BlackboardRef) -> None:
        super().__init__(name)
        self.target = target

    def object_h(self) -> np.ndarray:
        """The target in the Horizontal Frame [m] (3,)."""
        p_base, yaw = self.ctx.base_pose()
        return world_to_h(np.asarray(read_port(self.target)), p_base, yaw)

    def bearing(self) -> float:
        """Direction of the object from the base origin, in H [rad]."""
        p = self.object_h()
        return math.atan2(p[1], p[0])

    def shoulder_distance(self) -> float:
        """Horizontal distance shoulder → object [m]."""
        return shoulder_distance(self.object_h(), self.ctx.arm.shoulder_b)

    def wrist_on_circle(self) -> np.ndarray:
        """Wrist point on its circle towards the object (on the forbidden arc: A or B, on the
        latched side), :meth:`offset_on_circle_deg` to the right of that bearing (to its left
        after ``losses_to_switch`` lost Approaches: the changed strategy). Towards the front
        for an object on the right (to its left) stalled the base's turn in ``lost_object``
        (heading 44° short for 80 s); to the right is what the thrown sweeps measured.

        No offset for an object beyond A and B (seen at the end of a backward scan with J6 at
        its limit: an offset would turn the camera away from it); the wrist reference's rate
        limit smooths the step once the base has turned it inside. On the object's bearing
        the forearm can lie on the line of sight, J6 = 0, the wrist's
        singularity: J5 and J7 turn against each other at their rate bound and the object
        leaves the image (measured in ``sag_bottle`` with the stool at (2.53, 0.52), the robot
        facing 1.38 rad: J6 -0.2 rad, J5 spinning at 1.2 rad/s, lost 0.9 s in, five times).

        Where the obstacle map blocks the camera's sight line from that point to the object but
        not from its mirror across the bearing, the wrist goes to the mirror (latched in
        ``sight_flipped`` until the mirror is the blocked one). Offset into the shadow of a
        cabinet, the camera lost the bottle while it was centred in the image
        (``hidden_behind``: twice in 4 s, and the third Approach walked at the changed
        strategy's speed).
        """
        ctx, p_h = self.ctx, self.object_h()
        circle, side = ctx.circle, ctx.approach_side
        rel = p_h[:2] - circle.centre_h[:2]
        inside = circle.limit - abs(math.atan2(rel[1], rel[0]))  # [rad] within the arc
        offset = math.radians(self.offset_on_circle_deg(p_h)) if inside > 0.0 else 0.0
        if ctx.careful:
            offset = -offset
        if ctx.sight_flipped:
            offset = -offset
        point = circle.approach_point(p_h, offset, side)
        if offset != 0.0 and ctx.obstacles is not None:
            other = circle.approach_point(p_h, -offset, side)
            if not self.sight_clear(point) and self.sight_clear(other):
                ctx.sight_flipped = not ctx.sight_flipped
                return other
        return point

    def offset_on_circle_deg(self, p_h: np.ndarray) -> float:
        """The offset for the object at ``p_h`` in H: from its height above the shoulder
        (:func:`~sag_app.mission.sensed.circle_offset_deg`)."""
        p = self.ctx.params
        dz = float(p_h[2] - self.ctx.arm.shoulder_b[2])
        return circle_offset_deg(dz, p.circle_offset_deg, p.circle_offset_level_deg)

    def sight_clear(self, wr_h: np.ndarray) -> bool:
        """Whether the obstacle map leaves the sight line from a wrist point in H [m] (3,) to
        the object clear (:meth:`ObstacleMap.sight_clear`, :data:`SIGHT_RADIUS_M` wide)."""
        obstacles = self.ctx.obstacles
        assert obstacles is not None
        p_base, yaw = self.ctx.base_pose()
        target = np.asarray(read_port(self.target))
        a = h_to_world(wr_h, p_base, yaw)[:2]
        return obstacles.sight_clear(a, target[:2], SIGHT_RADIUS_M, target)

    def side_bearing(self) -> float:
        """The object's bearing [rad] unwrapped to the latched side: an object behind is
        turned to through that side, where the wrist point (and the camera) is."""
        bearing = self.bearing()
        if self.ctx.approach_side < 0.0 and bearing > 0.5 * math.pi:
            return bearing - 2.0 * math.pi
        if self.ctx.approach_side > 0.0 and bearing < -0.5 * math.pi:
            return bearing + 2.0 * math.pi
        return bearing

    def wr_speed(self) -> float | None:
        """The wrist reference's speed: the changed strategy moves it slower."""
        return self.ctx.params.careful_wr_speed if self.ctx.careful else None

    def held_for(self, ok: bool) -> bool:
        """True once ``ok`` has held for SETTLE_S without interruption."""
        if not ok:
            self._since = None
            return False
        if self._since is None:
            self._since = self.ctx.now
            return False
        return self.ctx.now - self._since >= SETTLE_S

    def initialise(self) -> None:
        """Reset the settle timer."""
        super().initialise()
        self._since = None


class ApproachStep(TargetLeaf):
    """A step of the Approach: its guard pre-empting it while it runs is a lost object."""

    def terminate(self, new_status: Status) -> None:
        """Count a loss (pre-empted while running), then release."""
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.ctx.approach_losses += 1
        super().terminate(new_status)


#: the Approach's first step looks at the estimate once the object is this long unseen [s]
#: (its guard allows 0.5 s)
LOOK_AFTER_S = 0.15


class WristToSearchCircle(ApproachStep):
    """Wrist point to the circle's intersection with the line base → object (eq. 13 tracks)."""

    def initialise(self) -> None:
        """Latch the Approach's side: the object's, or, for an object on the forbidden arc
        behind the arm, the side the wrist point is on (where the camera saw it). Clamping to
        the nearer limit instead sent the wrist from B across the front to A while the object
        stood behind (``sag_bottle``, stool at (-2.16, -1.38), facing 0.59 rad: J6 at its
        limit, lost 1 s in, five times)."""
        super().initialise()
        circle = self.ctx.circle
        rel = self.object_h()[:2] - circle.centre_h[:2]
        angle = math.atan2(rel[1], rel[0])
        if abs(angle) > circle.limit:
            wr = self.ctx.p_wr_h[:2] - circle.centre_h[:2]
            angle = math.atan2(wr[1], wr[0])
        self.ctx.approach_side = -front_side(angle)
        self.ctx.sight_flipped = False

    def update(self) -> Status:
        """SUCCESS once the wrist point is there. While no frame has shown the object for
        :data:`LOOK_AFTER_S`, the camera is pointed at the tracker's estimate by the look-at
        law instead of the image law (``mission.approach_look``; off in the paper's
        profile): found in a glimpse (the image's corner, the arm still swinging home), the
        object is out of the next frames, and the image law holds the wrist where it lost it
        (the room sweep: lost 1 s in, five times over)."""
        wr = self.wrist_on_circle()
        tracker = self.ctx.tracker
        unseen = self.ctx.now - tracker.last_seen_t > LOOK_AFTER_S
        if self.ctx.params.approach_look and tracker.p_w is not None and unseen:
            self.write_arm(wr, WristMode.LOOK, speed=self.wr_speed(), look_w=tracker.p_w)
        else:
            self.write_arm(wr, WristMode.IBVS, speed=self.wr_speed())
        self.stand()
        close = np.linalg.norm(self.ctx.p_wr_h - wr) < 0.05
        return Status.SUCCESS if self.held_for(bool(close)) else Status.RUNNING


class AlignHeading(ApproachStep):
    """Turn the base (trotting) until it faces the object; the wrist point follows the bearing.

    A turn that makes no progress (the measured heading error shrinks by less than
    :data:`STALL_PROGRESS` over :data:`STALL_S`) means the body is caught on something: the
    robot trots backwards for :data:`BACK_OFF_S` to free itself, then turns again. (Measured in
    ``lost_object``: after the bottle was taken away, the trunk pressed on the empty stool's seat
    and a thigh on the person who took it; the turn stalled 0.6 rad short for over 30 s.)
    """

    def __init__(self, name: str, target: BlackboardRef, tolerance_deg: float = 5.0) -> None:
        super().__init__(name, target)
        self.tolerance = math.radians(tolerance_deg)
        self._mark: tuple[float, float] | None = None  # (time, |error|) progress is measured from
        self._back_until = -math.inf

    def initialise(self) -> None:
        """Forget the progress of an earlier turn."""
        super().initialise()
        self._mark = None
        self._back_until = -math.inf

    def update(self) -> Status:
        """SUCCESS once facing the object."""
        bearing = self.side_bearing()
        self.write_arm(self.wrist_on_circle(), WristMode.IBVS, speed=self.wr_speed())
        now, yaw = self.ctx.now, self.ctx.base_pose()[1]
        if now < self._back_until:
            self.trot(v_forward=-BACK_OFF_SPEED, v_lateral=0.0, heading=yaw)
            return Status.RUNNING
        if self._stalled(now, abs(bearing)):
            self._back_until = now + BACK_OFF_S
            self._mark = None
        step = max(-MAX_HEADING_STEP, min(MAX_HEADING_STEP, bearing))
        self.trot(v_forward=0.0, v_lateral=0.0, heading=wrap_angle(yaw + step))
        return Status.SUCCESS if self.held_for(abs(bearing) < self.tolerance) else Status.RUNNING

    def _stalled(self, now: float, error: float) -> bool:
        """Whether the heading error has not shrunk by STALL_PROGRESS in the last STALL_S."""
        if self._mark is None or error < self._mark[1] - STALL_PROGRESS:
            self._mark = (now, error)
            return False
        return error > self.tolerance and now - self._mark[0] > STALL_S


class WalkToObject(ApproachStep):
    """Walk forward, heading along the camera (the wrist 'acts as a helm'), until the object is
    ``distance_m`` from the shoulder; then stand.

    Where the straight walk would take the body into a mapped obstacle, the walk follows a
    planned route to a clear stance instead (:class:`~sag_app.mission.route.Route`), the base
    facing the object from its origin, as the route's stances and clearances have it (the
    camera's heading differs by the wrist point's parallax; followed on the route, it turned
    the body's corner onto ``hidden_behind``'s cabinet), the route walked forward and
    sideways. Where the guard stands the straight walk in (the object's support
    reaches nearer than the footprint allows) within :data:`BLOCKED_SLACK_M` of the distance,
    the walk ends there: standing on, it would wait for good. Farther out, a straight walk the
    guard stands is planned around, whatever the route's own test of it says (in
    ``hidden_behind`` the route held the walk past the cabinet's corner clear, the guard
    stood it 0.85 m short, and the robot stood there to the end of the run). Near enough, but on
    a side of the object where the Grasp found it out of reach, the walk goes on along the
    route to a stance on another side (``MissionContext.unreachable_stances``)."""

    def __init__(self, name: str, target: BlackboardRef, distance_m: float = 0.7) -> None:
        super().__init__(name, target)
        self.distance = distance_m
        self.route: Route | None = None

    def initialise(self) -> None:
        """A new walk: a new route."""
        super().initialise()
        if self.route is None and self.ctx.obstacles is not None:
            shoulder_x = float(self.ctx.arm.shoulder_b[0])
            self.route = Route(self.ctx.obstacles, shoulder_x, self.ctx.unreachable_stances)
        if self.route is not None:
            self.route.reset()
            self.ctx.route = self.route

    def update(self) -> Status:
        """SUCCESS once close enough."""
        p = self.ctx.params
        extra = 0.0 if self.route is None else self.route.extra  # a farther stance's
        remaining = self.shoulder_distance() - self.distance - extra
        self.write_arm(self.wrist_on_circle(), WristMode.IBVS, speed=self.wr_speed())
        if remaining <= 0.0 and not self._out_of_reach_here():
            self.stand()
            return Status.SUCCESS
        v_max = p.careful_walk_speed if self.ctx.careful else p.walk_speed
        speed = approach_speed(remaining, v_max)
        route = self.route
        # the guard would stand the straight walk
        stood = self.walk_stood(speed)
        if route is not None:
            p_base, yaw = self.ctx.base_pose()
            target = np.asarray(read_port(self.target))
            around = stood and remaining > BLOCKED_SLACK_M
            route.update(self.ctx.now, p_base[:2], target, self.distance, straight_stood=around)
            if route.waypoints:
                v_f, v_l = route.velocity(p_base[:2], yaw, max(speed, 0.5 * v_max))
                # facing the object from the base, as the route's stances and clearances have it
                self.trot(v_forward=v_f, v_lateral=v_l, heading=wrap_angle(yaw + self.bearing()))
                return Status.RUNNING
        if remaining <= 0.0 or (remaining <= BLOCKED_SLACK_M and stood):
            self.stand()  # (near, on a side out of reach, and no route to another: stand)
            return Status.SUCCESS
        self.trot(v_forward=speed, v_lateral=0.0, heading=self.ctx.camera_yaw)
        return Status.RUNNING

    def _out_of_reach_here(self) -> bool:
        """Whether the base stands on a side of the object where the Grasp found it out of
        reach (the walk goes on, along the route to a stance on another side)."""
        if self.route is None:
            return False
        target = np.asarray(read_port(self.target))
        return self.route.on_avoided_side(self.ctx.base_pose()[0][:2], target)
