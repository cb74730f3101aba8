"""Grasp (paper Sec. III-C): wrist at the object's height and closer, walk the object into the
workspace, pitch the base (eq. 14, in full within the legs' limit); then, from a fresh
still-camera detection, vision off, reach open loop and close the gripper.

Where the paper's geometry cannot reach (a low seat: the wrist point at the object's height is
inside the trunk or beyond the arm's reach even with the base at its pitch limit), the wrist
point is lifted over the trunk while preparing and the final approach dips just as much as it
must (:func:`~sag_app.mission.geometry.grasp_dip`); the documentation's departures
(``docs/departures/base-pitch.md``, ``prepare-point.md``, ``grasp-dip.md``) give the numbers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from py_trees.common import Status

from sag_app.control.references import ArmReference, GaitMode, GripperReference, WristMode
from sag_app.mission.approach import TargetLeaf
from sag_app.mission.context import MissionContext
from sag_app.mission.crouch import (
    CROUCH_DIP_MAX,
    CROUCH_M,
    STAND_HEIGHT_M,
    crouch_reach,
    needs_crouch,
    reach_from_stand,
)
from sag_app.mission.events import GraspEvent
from sag_app.mission.geometry import (
    ARM_FOLD_M,
    ARM_REACH_M,
    ARM_STRETCHED_M,
    approach_unit,
    grasp_dip,
    grasp_distance,
    grasp_pitch,
    prepare_point,
    rot_y_v,
)
from sag_app.mission.leaf import MissionLeaf
from sag_app.mission.reference_owner import ReferencePart
from sag_app.mission.sensed import (
    grasp_floor,
    grasp_opening,
    measured_face_yaw,
    measured_height,
    measured_radius,
    measured_width,
    radius_from_width,
    surface_to_axis,
)
from sag_app.robot.frames import world_to_h
from sag_app.tree.ports import BlackboardRef, read_port
from sag_app.vision.detector import Detection, DetectionStatus
from sag_app.vision.kinds import nearest_kind


class Gripper(MissionLeaf):
    """Command the pad opening; SUCCESS after ``close_time_s`` (the fingers are position
    servos with a force limit, so a closed gripper squeezes whatever is between the pads)."""

    def __init__(self, name: str, opening_m: float) -> None:
        super().__init__(name)
        self.opening = opening_m

    def update(self) -> Status:
        """Hold the opening; once closing, feed the expected payload's weight forward at the EE.

        A person may let go of the bottle as soon as the pads squeeze it (a handover); without
        the feed-forward the soft arm gives under its weight (0.52 kg at the EE of the welded
        arm: 0.25 m, ``tests/test_arm.py``).
        """
        self.owner.write(ReferencePart.GRIPPER, GripperReference(opening=self.opening))
        if self.opening <= 0.0 and self.elapsed >= 0.5 * self.ctx.params.close_time_s:
            arm: ArmReference = self.owner.read(ReferencePart.ARM)
            weight = self.ctx.payload_weight_h()
            self.owner.write(ReferencePart.ARM, dataclasses.replace(arm, f_ee_h=weight))
        return Status.SUCCESS if self.elapsed >= self.ctx.params.close_time_s else Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Keep the gripper where it is (never let go of an object on pre-emption)."""
        self.owner.release(ReferencePart.GRIPPER)
        super().terminate(new_status)


def grasp_height(
    ctx: MissionContext, z_obj: float, p_base_z: float, dip: float = 0.0, drop: float = 0.0
) -> float:
    """The grasp's height [m] in H for an object estimated at ``z_obj`` in H, the base at
    ``p_base_z`` in the world: ``grasp_below_centre`` below the estimate, but no lower than
    :func:`~sag_app.mission.sensed.grasp_floor` over the object's measured lower edge (the
    tracker's ``low_z``: its support's top), for a hand pitched ``dip`` [rad] down, plus
    ``drop`` [m] (a point the end-effector hangs that far below: the prepared wrist point)."""
    z = z_obj - ctx.params.grasp_below_centre
    low = ctx.tracker.low_z
    if low is None:
        return z
    return max(z, grasp_floor(low, dip) - p_base_z + drop)


def hand_under_floor(ctx: MissionContext, base_z: float) -> float | None:
    """How far [m] the hand's lowest point, the base at ``base_z`` [m] and the arm as it is in
    H, lies under :func:`~sag_app.mission.sensed.grasp_floor` over the object's support (the
    tracker's ``low_z``) at the hand's measured dip (negative: over it). None while no
    support is measured."""
    low = ctx.tracker.low_z
    if low is None:
        return None
    hand = ctx.p_ee_h - ctx.p_wr_h
    dip = math.asin(min(1.0, max(0.0, -float(hand[2]) / max(float(np.linalg.norm(hand)), 1e-6))))
    return grasp_floor(low, dip) - base_z - float(ctx.p_ee_h[2])


class _PrepareLeaf(TargetLeaf):
    def low_grasp(self) -> float | None:
        """The grasp height above the floor [m] when it is below what the standing base
        reaches (:func:`~sag_app.mission.crouch.needs_crouch`: the base will crouch); None
        for the paper's grasp."""
        p_base, _ = self.ctx.base_pose()
        z = grasp_height(self.ctx, float(self.object_h()[2]), p_base[2]) + float(p_base[2])
        return z if needs_crouch(z, self.ctx.arm.shoulder_b, self.ctx.params) else None

    def surface_offset(self) -> float:
        """How far in front of the object's axis its estimate lies [m], from the latest
        image's width (:func:`~sag_app.mission.sensed.surface_to_axis`)."""
        p, det = self.ctx.params, self.ctx.tracker.latest
        if det is None or not math.isfinite(det.width_n * det.depth):
            return surface_to_axis(0.5 * (p.radius_bounds[0] + p.radius_bounds[1]))
        return surface_to_axis(radius_from_width(det.width_n, det.depth, p.radius_bounds))

    def shoulder_h(self) -> np.ndarray:
        """The shoulder in H with the base at its measured pitch [m] (3,)."""
        return rot_y_v(self.ctx.arm.shoulder_b, self.ctx.base_pitch())

    def prepare_goal(self) -> np.ndarray:
        """Wrist point at the object's height, ``camera_standoff`` behind the grasp's wrist point
        on the horizontal line from the shoulder (paper III-C), lifted over the trunk where that
        point is inside it (low seats before the base has pitched; the camera then looks down at
        the object, and the forearm, pointing down from the elbow, stays off J6 = 0).

        No lower than keeps the fingers over the object's support
        (:func:`~sag_app.mission.sensed.grasp_floor`, its top the blob's lower edge) with the
        hand pitched down by :data:`PREPARED_PITCH`: the camera sits above the gripper's axis,
        so looking at the object from behind it pitches the hand down. From a prepared point
        level with a short object (a mug on a table) the fingers were below the table's top and
        the reach drove them into its edge (the room sweep)."""
        ctx = self.ctx
        p, pitch, base_z = ctx.params, ctx.base_pitch(), float(ctx.base_pose()[0][2])
        obj = self.object_h()
        drop = p.wr_to_ee * math.sin(PREPARED_PITCH)  # the end-effector under the wrist point
        obj[2] = grasp_height(ctx, float(obj[2]), base_z, PREPARED_PITCH, drop)
        return prepare_point(
            obj, self.shoulder_h(), pitch, p.wr_to_ee, p.camera_standoff, p.min_standoff
        )

    def prepare_wrist(self, speed: float | None = None) -> np.ndarray:
        """Write the prepared wrist point (IBVS keeps the object in view), its reference moving
        at ``speed`` [m/s] (``prepare_wr_speed`` if None); return the goal."""
        wr = self.prepare_goal()
        self.write_arm(
            wr, WristMode.IBVS, speed=self.ctx.params.prepare_wr_speed if speed is None else speed
        )
        return wr

    def at_prepared(self, wr: np.ndarray) -> bool:
        """The wrist point is at ``wr`` (the looser tolerance after the patience time)."""
        err = float(np.linalg.norm(self.ctx.p_wr_h - wr))
        return err < (PREPARE_LOOSE_TOL_M if self.elapsed > PREPARE_PATIENCE_S else PREPARE_TOL_M)


#: the hand's downward pitch at the prepared point, centring the object from 0.3-0.4 m behind
#: it with the camera 5.75 cm above the gripper's axis (the end-effector 4 cm under the wrist
#: point there, 8°, in the room sweep's seed 47) [rad]
PREPARED_PITCH = math.radians(10.0)
#: a hand whose lowest point is more than this under its floor over the support lifts before
#: the reach, to this much over it [m] ...
LIFT_SLACK_M = 0.005
#: ... for at most this long [s] (within the reach's 5 s)
LIFT_TIME_S = 1.5
#: a reach turned square onto a box's face by more than this [rad] goes first to a point this
#: far back along its approach [m], then straight in: turning on the way, the fingers swept
#: into the box's corner and pushed it off the pads' line (the room sweep). The turns after
#: a halted reach go in one stage: staged, a mug's turned reach swept a finger onto its table
STAGED_TURN_RAD = math.radians(5.0)
REACH_STANDOFF_M = 0.10
#: the prepared wrist point counts as reached within this distance [m] ...
PREPARE_TOL_M = 0.05
#: ... or, after PREPARE_PATIENCE_S [s], within this one [m]
PREPARE_LOOSE_TOL_M = 0.10
PREPARE_PATIENCE_S = 5.0
#: the grasp's frames must measure another kind this much nearer (log scale) than the target's
#: to reject what they see (a can 0.066 x 0.122 m and a box 0.06-0.085 x 0.15 m are 0.21 apart)
KIND_MARGIN = 0.15
#: ... in at least this many frames with the whole blob and both its edges
KIND_MIN_FRAMES = 3
#: a wrist point that has moved less than this [m] for this long [s] is at rest
REST_M = 0.01
REST_S = 2.0
#: the crouched base counts as down within this of its height reference [m]
CROUCH_TOL_M = 0.02
#: the walk into the workspace ends within this distance of its goal [m] ...
WALK_TOL_M = 0.03
#: ... or, when the map's guard stands its walk forward (the object's support in the way),
#: within this distance [m]: the reach has that much farther to go (what ``grasp_wr_reach``'s
#: upper bound, 0.68 m, leaves above its 0.55 m); where it stands its walk back (something
#: behind the robot), as near as leaves the grasp's wrist point this far outside the folded
#: arm (ARM_FOLD_M) [m]
WALK_STOOD_TOL_M = 0.13
WALK_BACK_FOLD_MARGIN_M = 0.05
#: stood farther out than WALK_STOOD_TOL_M this long [s], the walk in ends (reachable from
#: there) or fails (out of reach)
STOOD_S = 1.0


class WristToObjectHeight(_PrepareLeaf):
    """Wrist point down to the object's height and closer in; the base stands.

    When the Approach stopped with the object a few cm closer than usual (straight ahead,
    ~0.65 m from the shoulder), the elbow (J4) reaches its limit and the soft Shelbow spring
    holds the wrist 5-7 cm short of the prepared point for good (measured in ``sag_behind``);
    after :data:`PREPARE_PATIENCE_S` the looser tolerance accepts that, and the next leaves
    (walk into the workspace, pitch) go on from there. So does a wrist point out of the arm's
    reach (:data:`~sag_app.mission.geometry.ARM_REACH_M` from the shoulder: a low object from
    a stance farther out beside a wide table, the room sweep) once the arm has come to rest
    after that time: the walk into the workspace brings the object nearer.
    """

    def initialise(self) -> None:
        """Forget where the wrist point last moved."""
        super().initialise()
        self._moved: tuple[float, np.ndarray] | None = None

    def update(self) -> Status:
        """SUCCESS once there (held for the settle time)."""
        wr = self.prepare_wrist()
        self.stand()
        there = self.at_prepared(wr) or (
            self.elapsed > PREPARE_PATIENCE_S
            and float(np.linalg.norm(wr - self.shoulder_h())) > ARM_REACH_M
            and self._at_rest()
        )
        return Status.SUCCESS if self.held_for(there) else Status.RUNNING

    def _at_rest(self) -> bool:
        """The measured wrist point has moved less than :data:`REST_M` for :data:`REST_S`."""
        ctx = self.ctx
        if self._moved is None or np.linalg.norm(ctx.p_wr_h - self._moved[1]) > REST_M:
            self._moved = (ctx.now, ctx.p_wr_h.copy())
        return ctx.now - self._moved[0] >= REST_S


class WalkIntoWorkspace(_PrepareLeaf):
    """Walk slowly (forward or back) until the object is where the pitch of eq. 14 will bring
    the grasp's wrist point ``grasp_wr_reach`` from the shoulder
    (:func:`~sag_app.mission.geometry.grasp_distance`), or to within :data:`WALK_STOOD_TOL_M`
    of it where the map's guard stands the walk (a table's edge); or, too near, where the
    guard stands the walk back (an obstacle behind the robot, the room sweep) and the grasp's
    wrist point stays :data:`WALK_BACK_FOLD_MARGIN_M` outside the folded arm.

    Stood farther out than that for :data:`STOOD_S` (the object deep on a table, or the
    footprint's front at a table's corner), the grasp is planned from where the robot stands
    (:func:`~sag_app.mission.crouch.reach_from_stand`: eq. 14's pitch for this distance, or
    crouched, at any dip the reach may take): SUCCESS where it is within the arm's reach;
    else FAILURE, an ``out_of_reach`` event, and the stance's side of the object noted
    (``MissionContext.unreachable_stances``): the next Approach stands on another side.

    Before it fails, the walk goes on once with the guard's footprint fronted by the body's
    own front (``mission.obstacles.dock_front_m``, the map's ``dock``): the footprint's
    front is 0.14 m longer than the robot, for the walks of the Approach; here, at the walk's
    0.05-0.15 m/s, straight at the object, the body's front with the margin suffices. Stood
    again for :data:`STOOD_S` (or already stood by that footprint), the reach is judged as
    above. In the room sweep three rooms stood 1.12-1.24 m from the object at a table's
    corner, out of reach; on the body's front their objects are held."""

    def initialise(self) -> None:
        """Not stood yet; the footprint's own front."""
        super().initialise()
        self._stood_since: float | None = None
        self._dock = False

    def update(self) -> Status:
        """SUCCESS once the object is at that distance (within 3 cm)."""
        self.prepare_wrist()
        p = self.ctx.params
        z_obj = grasp_height(self.ctx, float(self.object_h()[2]), self.ctx.base_pose()[0][2])
        low = self.low_grasp()
        offset = 0.0
        if low is not None:  # the distance is the axis's, the estimate on the near surface
            offset = self.surface_offset()
            goal = crouch_reach(low, self.ctx.arm.shoulder_b, p.wr_to_ee) - offset
        else:
            goal = grasp_distance(
                self.ctx.arm.shoulder_b,
                z_obj,
                p.wr_to_ee,
                p.grasp_wr_reach,
                p.pitch_gain,
                p.pitch_limit,
            )
        remaining = self.shoulder_distance() - goal
        if abs(remaining) <= WALK_TOL_M:
            self.stand()
            return Status.SUCCESS
        yaw = self.ctx.base_pose()[1]
        speed = math.copysign(float(np.clip(abs(remaining), 0.05, 0.15)), remaining)
        back_tol = p.grasp_wr_reach - ARM_FOLD_M - WALK_BACK_FOLD_MARGIN_M
        stood = remaining >= -back_tol and self.walk_stood(speed, self._dock)  # (from there)
        if remaining <= WALK_STOOD_TOL_M and stood:
            self.stand()  # as near (far) as the object's support (what is behind) lets it
            return Status.SUCCESS
        now = self.ctx.now
        if not (stood and remaining > WALK_STOOD_TOL_M):
            self._stood_since = None
        elif self._stood_since is None:
            self._stood_since = now
        elif now - self._stood_since >= STOOD_S:
            self.stand()
            if low is not None:
                z_h, crouch = low - (STAND_HEIGHT_M - CROUCH_M), True
            else:
                z_h, crouch = z_obj, False
            x_so = self.shoulder_distance() + offset
            if reach_from_stand(z_h, x_so, self.ctx.arm.shoulder_b, p, crouch):
                return Status.SUCCESS
            if self._may_dock(speed):
                self._dock, self._stood_since = True, None
                self.feedback_message = "out of reach: the last steps with the body's front"
                return Status.RUNNING
            self.ctx.note_unreachable(np.asarray(read_port(self.target)))
            return Status.FAILURE
        self.trot(dock=self._dock, v_forward=speed, v_lateral=0.0, heading=yaw + self.bearing())
        return Status.RUNNING

    def _may_dock(self, speed: float) -> bool:
        """Whether the walk may go on with the docking footprint: not yet, one is set, and
        it would not stand the walk too."""
        dock_front = self.ctx.params.obstacles.dock_front_m
        return not self._dock and dock_front is not None and not self.walk_stood(speed, True)


class PitchToObject(_PrepareLeaf):
    """Pitch the base towards the object, θ = atan(z_so / x_so) (eq. 14), within the legs'
    limit; the wrist point follows down to the object's height as the trunk leans out of its
    way.

    Crouching instead (:mod:`~sag_app.mission.crouch`), the base goes no lower than puts the
    hand's lowest point at its floor over the object's support (:func:`hand_under_floor`),
    and the prepared point's reference moves faster by the base's measured vertical speed, so
    the hand keeps its height in the world while the base goes down. A red can on a 0.17 m
    table: the crouch began with the hand 9 cm over the table's top and 0.38 m under its
    prepared point; the base went down at its 0.1 m/s, the reference rose at the wrist's
    0.06 m/s, and the fingers came down onto the table."""

    def update(self) -> Status:
        """SUCCESS once the pitch is reached and the wrist point is there."""
        ctx, p = self.ctx, self.ctx.params
        crouch = self.low_grasp() is not None  # crouch, level, instead of pitching
        speed = p.prepare_wr_speed
        if crouch:
            assert ctx.state is not None
            speed += abs(float(ctx.state.v[2]))  # the base's speed along its z, level
        wr = self.prepare_wrist(speed)
        rel = self.object_h() - ctx.arm.shoulder_b
        x_so = float(np.hypot(rel[0], rel[1]))
        pitch = grasp_pitch(np.array([x_so, 0.0, rel[2]]), p.pitch_gain, p.pitch_limit)
        height = STAND_HEIGHT_M - CROUCH_M if crouch else STAND_HEIGHT_M
        pitch = 0.0 if crouch else pitch
        lowest = height
        if crouch:
            base_z = float(ctx.base_pose()[0][2])
            short = hand_under_floor(ctx, base_z)
            if short is not None:  # the hand over its floor: the base goes down that much
                lowest = min(STAND_HEIGHT_M, max(height, base_z + short))
        stand = {"v_forward": 0.0, "v_lateral": 0.0, "pitch": pitch, "height": lowest}
        self.write_base(gait=GaitMode.STAND, **stand)
        down = not crouch or abs(float(ctx.base_pose()[0][2]) - height) < CROUCH_TOL_M
        reached = abs(ctx.base_pitch() - pitch) < 0.03 and self.at_prepared(wr) and down
        return Status.SUCCESS if self.held_for(reached) else Status.RUNNING


class ComputeGraspPose(_PrepareLeaf):
    """Fuse fresh still-camera detections into the grasp pose ``pose`` (world [m] (3,)).

    The open-loop reach must not start from a stale estimate, or one taken while the camera
    moved (the tracker's filtered position lags a moving camera, and a frame taken while the
    wrist turns is located with the pose of its time, the camera's motion blurring nothing but
    adding the latency's error). Only detections whose frames were taken after this leaf
    started, while the base (standing: the gait stops trotting in place) and the arm have been
    still (:meth:`MissionContext.camera_still`),
    located with depth (status OK) count (a blob clipped by the image border too: at the
    prepared standoff the bottle fills the image's height); the mean of
    ``grasp_fuse_frames`` of them is the pose. RUNNING until then (the prepare's time limit
    bounds the wait); the base stands and the wrist point holds its prepared goal meanwhile.
    """

    def __init__(self, name: str, target: BlackboardRef, pose: BlackboardRef) -> None:
        super().__init__(name, target)
        self.pose = pose
        self._samples: list[np.ndarray] = []
        self._detections: list[Detection] = []
        self._still_since: float | None = None
        self._last_t = -math.inf

    def initialise(self) -> None:
        """Start a new fusion."""
        super().initialise()
        self._samples, self._still_since, self._last_t = [], None, -math.inf
        self._detections = []

    def update(self) -> Status:
        """Collect; write the pose and SUCCESS once enough still frames are in."""
        ctx = self.ctx
        self.prepare_wrist()
        self.write_base(gait=GaitMode.STAND, v_forward=0.0, v_lateral=0.0, yaw_rate=0.0)
        if not ctx.camera_still():
            self._still_since, self._samples, self._detections = None, [], []
            return Status.RUNNING
        if self._still_since is None:
            self._still_since = ctx.now
        det = ctx.tracker.latest
        if det is not None and det.t > self._last_t:
            self._last_t = det.t
            usable = det.status is DetectionStatus.OK and np.isfinite(det.p_w).all()
            if usable and det.t >= self._still_since:
                self._samples.append(np.asarray(det.p_w, dtype=float))
                self._detections.append(det)
        if len(self._samples) < ctx.params.grasp_fuse_frames:
            return Status.RUNNING
        pose = np.mean(self._samples, axis=0)
        seen_kind = self.check_kind()
        if seen_kind is not None:
            ctx.tracker.reject(ctx.now, seen_kind, pose)  # not what it was told: look elsewhere
            self.feedback_message = f"a {seen_kind}, not a {ctx.target_kind}: rejected"
            return Status.FAILURE
        self.pose.set(self._on_axis(pose))
        ctx.object_width_m = measured_width(self._detections)
        ctx.object_face_yaw_w = measured_face_yaw(self._detections)
        return Status.SUCCESS

    def check_kind(self) -> str | None:
        """The kind the fused frames measure (:mod:`sag_app.vision.kinds`: the mask's width,
        the blob's upper edge's height less its lower edge's, medians over the frames clear of
        the image border with both edges), if it is not the target's: nearer another kind's
        size by more than :data:`KIND_MARGIN` than the target's. None (take it) when it is
        the target's, too near to tell, or measured in fewer than :data:`KIND_MIN_FRAMES`."""
        ctx = self.ctx
        if ctx.target_kind is None or not ctx.kinds:
            return None
        full = [d for d in self._detections if math.isfinite(d.z_top_w - d.z_low_w)]
        if sum(not d.touches_border for d in full) < KIND_MIN_FRAMES:
            return None
        width, height = measured_width(full), measured_height(full)
        if width is None or height is None or width <= 0.0 or height <= 0.0:
            return None
        target = next(k for k in ctx.kinds if k.name == ctx.target_kind)
        best = nearest_kind(ctx.kinds, width, height)
        if best is target or target.distance(width, height) - best.distance(width, height) <= (
            KIND_MARGIN
        ):
            return None
        return best.name

    def surface_to_axis(self) -> float:
        """``mission.surface_to_axis``, or (none) the fused frames' measured radius
        (:func:`~sag_app.mission.sensed.measured_radius`) times sqrt(3)/2; where no frame gave
        a clear silhouette, the radius is the middle of ``radius_bounds``."""
        p = self.ctx.params
        if p.surface_to_axis is not None:
            return p.surface_to_axis
        radius = measured_radius(self._detections, p.radius_bounds)
        if radius is None:
            radius = 0.5 * (p.radius_bounds[0] + p.radius_bounds[1])
        return surface_to_axis(radius)

    def _on_axis(self, target: np.ndarray) -> np.ndarray:
        """The detected point moved onto the object's axis.

        The detector's 3D point lies on the visible surface (median depth under the mask), about
        ``(sqrt(3)/2) r`` in front of a cylinder's axis; the grasp centres the pads on the axis,
        so the point is pushed :meth:`surface_to_axis` further along the horizontal line of sight.
        """
        p_base, _ = self.ctx.base_pose()
        sight = target[:2] - p_base[:2]
        target = target.copy()
        target[:2] += self.surface_to_axis() * sight / max(float(np.linalg.norm(sight)), 1e-6)
        return target


class ReachGraspPose(MissionLeaf):
    """Open-loop reach (vision off) to the grasp pose: end-effector on the object, the wrist
    point at the object's height behind it on the horizontal line from the shoulder (paper
    III-C), or, where that point is out of reach or inside the trunk, on the least dipped line
    that works (:func:`~sag_app.mission.geometry.grasp_dip`). The pose is computed once, from
    the object position fused by ComputeGraspPose, with the base at its measured pitch; the
    arm's REACH mode solves the arm joints for it once and follows a smooth path (vision is
    off: too close to see).

    After a reach that stopped short of the object (halted by its time limit: in the room
    sweep, a mug's handle across the pads' closing line held a finger on it), the next comes
    from another side: the approach turned about the vertical through the object by
    ``reach_turns_deg`` (:meth:`MissionContext.reach_turn`), so the pads close across
    another line. A box's approach from the side is turned, besides, square onto the face
    its frames measured nearest (:meth:`MissionContext.face_turn`; not a crouched grasp
    from above, whose pads' line the turn would swing with the wrist point: not measured on
    its own, see ``docs/departures/box-faces.md``); that reach goes first to
    :data:`REACH_STANDOFF_M` back along its approach, then straight in.

    A planned wrist point beyond the stretched arm (:data:`~sag_app.mission.geometry.
    ARM_STRETCHED_M` from the shoulder) is not reached for: the leaf fails at once (an
    ``out_of_reach`` event, the stance's side noted: ``MissionContext.note_unreachable``),
    and the recovery prepares the next attempt (a box squared onto a face 45° from the
    approach, in the room sweep, put the wrist point 0.86 m out). Reached for, the
    arm's joint solution was a least-squares compromise 1.76 m off, and the arm's swing
    towards it threw the base about until it fell (the room sweep: a second reach planned
    0.92 m from the shoulder).
    """

    def __init__(self, name: str, pose: BlackboardRef) -> None:
        super().__init__(name)
        self.pose = pose
        self._goal: tuple[np.ndarray, np.ndarray] | None = None
        self._heading = 0.0
        self._last_ee: tuple[float, np.ndarray] | None = None
        self._lift: tuple[np.ndarray, np.ndarray] | None = None  # wrist point, wrist joints
        self._stand_off: tuple[np.ndarray, np.ndarray] | None = None  # wrist point, EE
        self.dip = 0.0  # the planned approach's dip below the horizontal [rad]

    def update(self) -> Status:
        """Lift a hand that starts too low over the support (:meth:`_lifted`), then plan the
        grasp pose once and reach it."""
        ctx, p = self.ctx, self.ctx.params
        p_base, yaw = ctx.base_pose()
        if self._goal is None and not self._lifted(float(p_base[2])):
            self.write_base(v_forward=0.0, v_lateral=0.0, yaw_rate=0.0, heading=self._heading)
            return Status.RUNNING
        if self._goal is None:  # the pose is planned once (the arm's REACH mode plans the path)
            centre = world_to_h(np.asarray(read_port(self.pose)), p_base, yaw)
            pitch = ctx.base_pitch()
            shoulder = rot_y_v(ctx.arm.shoulder_b, pitch)
            lo, hi = math.radians(p.grasp_dip_deg), math.radians(p.grasp_dip_max_deg)
            obj, self.dip, turn, face = centre.copy(), 0.0, ctx.reach_turn(), 0.0
            if p_base[2] < STAND_HEIGHT_M - 0.5 * CROUCH_M:  # crouched: a grasp from above
                hi = CROUCH_DIP_MAX
            else:  # square onto a box's face, from the approach's heading in the world
                rel = centre[:2] - shoulder[:2]
                face = ctx.face_turn(yaw + math.atan2(float(rel[1]), float(rel[0])))
            turn += face
            for _ in range(2):  # the dip, then the height clear of the support at that dip
                obj[2] = grasp_height(ctx, float(centre[2]), p_base[2], self.dip)
                self.dip = grasp_dip(obj, shoulder, pitch, p.wr_to_ee, lo, max(lo, hi), turn)
            u = approach_unit(shoulder, obj, self.dip, turn)
            wr = obj - p.wr_to_ee * u
            if float(np.linalg.norm(wr - shoulder)) > ARM_STRETCHED_M:
                ctx.note_unreachable(np.asarray(read_port(self.pose)))
                return Status.FAILURE  # out of the arm's reach: not reached for
            self._goal = (wr, obj)
            if abs(face) > STAGED_TURN_RAD:
                back = REACH_STANDOFF_M * u
                self._stand_off = (self._goal[0] - back, obj - back)
        wr, ee = self._goal if self._stand_off is None else self._stand_off
        self.write_arm(wr, WristMode.REACH, ee)
        self.owner.write(
            ReferencePart.GRIPPER, GripperReference(opening=grasp_opening(ctx.object_width_m))
        )
        self.write_base(v_forward=0.0, v_lateral=0.0, yaw_rate=0.0, heading=self._heading)
        p_ee = ctx.p_ee_h
        on_target = np.linalg.norm(p_ee - ee) < p.reach_tol and self._settled(p_ee)
        if on_target and self._stand_off is not None:
            self._stand_off = None  # there: now straight in
            return Status.RUNNING
        return Status.SUCCESS if on_target and self.elapsed > 1.0 else Status.RUNNING

    def _lifted(self, base_z: float) -> bool:
        """Is the hand's lowest point clear of the object's support (the tracker's ``low_z``),
        :func:`~sag_app.mission.sensed.grasp_floor` at the hand's measured dip? If not, the wrist
        point rises (the wrist joints held, vision off), for at most :data:`LIFT_TIME_S`.

        The prepared hand's dip is the visual servo's (the camera above the gripper's axis
        looks down at the object), not :data:`PREPARED_PITCH`: in the room sweep (a mug on a
        0.60 m table) it was 12.7 deg with the wrist point 1 cm under its goal, the end-effector
        2.1 cm lower than planned, and the open-loop path, sagging 1 cm on the soft Shelbow,
        put a finger on the table."""
        ctx = self.ctx
        if self.elapsed > LIFT_TIME_S:
            return True
        short = hand_under_floor(ctx, base_z)
        if short is None:
            return True
        if self._lift is None:
            if short <= LIFT_SLACK_M:
                return True
            assert ctx.state is not None
            self._lift = (ctx.p_wr_h + np.array([0.0, 0.0, short + LIFT_SLACK_M]),
                          ctx.state.q[ctx.arm.wrist_q].copy())  # fmt: skip
        elif short <= 0.0:
            return True
        self.write_arm(self._lift[0], WristMode.HOLD, q_wr_d=self._lift[1])
        return False

    def _settled(self, p_ee: np.ndarray) -> bool:
        """Has the end-effector (joint kinematics, in H) come to rest, below
        ``reach_settle_speed``? Closing on the move leaves the object wherever the pads meet it:
        in ``thrown_bottle`` seed 2 (circle offset 40) the close began 0.15 m/s short, the
        bottle's axis 22 mm beyond the pads' centre, past their 19 mm half-depth, and the
        fingers squeezed it out of the hand during the carry."""
        now, last = self.ctx.now, self._last_ee
        self._last_ee = (now, p_ee.copy())
        if last is None or now <= last[0]:
            return False
        speed = float(np.linalg.norm(p_ee - last[1])) / (now - last[0])
        return speed < self.ctx.params.reach_settle_speed

    def initialise(self) -> None:
        """Forget the previous goal; hold the base heading where it is now.

        The goal is planned once, in H: a base still turning towards the heading the walk
        left behind would carry it away from the object (measured in ``sag_behind``: 0.076 rad
        of yaw during the reach, the pads 11 cm beside the bottle).
        """
        super().initialise()
        self._goal = None
        self._lift = None
        self._stand_off = None
        self._last_ee = None
        self._heading = self.ctx.base_pose()[1]

    def terminate(self, new_status: Status) -> None:
        """A reach halted while running (by its time limit) never got to the object: log the
        attempt as MISSED (GraspHeld logs the misses of reaches that got there), and count it
        (:attr:`MissionContext.blocked_reaches`: the next reach comes from another side)."""
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.ctx.events.record(self.ctx.now, GraspEvent.MISSED)
            self.ctx.blocked_reaches += 1
        super().terminate(new_status)


class PitchBase(MissionLeaf):
    """Command a base pitch; SUCCESS once reached.

    With ``keep_nose_up``, a base pitched nose up (a high grasp) when the leaf starts holds
    that pitch instead: levelling it turns the arm, its joints held, forward and down about
    the trunk, and the closed hand with it, into the object's support (measured in
    ``shelf_box``: the carton came down 0.2 m, the wrist onto the shelf). A nose-down pitch
    (a low grasp) levels, which lifts the hand.
    """

    def __init__(self, name: str, pitch_deg: float, keep_nose_up: bool = False) -> None:
        super().__init__(name)
        self.pitch = math.radians(pitch_deg)
        self.keep_nose_up = keep_nose_up
        self._goal = self.pitch

    def initialise(self) -> None:
        """The goal: ``pitch_deg``, or the nose-up pitch the base has now (``keep_nose_up``)."""
        super().initialise()
        now = self.ctx.base_pitch()
        self._goal = now if self.keep_nose_up and now < self.pitch else self.pitch

    def update(self) -> Status:
        """Hold the pitch, the base at its standing height (a crouched base stands up)."""
        self.write_base(pitch=self._goal, height=STAND_HEIGHT_M)
        reached = abs(self.ctx.base_pitch() - self._goal) < 0.03
        return Status.SUCCESS if reached and self.elapsed > 0.5 else Status.RUNNING
