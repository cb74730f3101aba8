"""Grasp (paper Sec. III-C): wrist at the object's height and closer, walk the object into the
workspace, pitch the base (eq. 14); then, vision off, reach open loop and close the gripper."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from py_trees.common import Status

from sag_app.control.references import ArmReference, GripperReference, WristMode
from sag_app.mission.approach import TargetLeaf
from sag_app.mission.events import GraspEvent
from sag_app.mission.geometry import grasp_pitch, world_to_h
from sag_app.mission.leaf import MissionLeaf
from sag_app.tree.ports import BlackboardRef, read_port
from sag_app.tree.reference_owner import ReferencePart

#: lowest wrist point over the trunk while preparing [m in H] (trunk top at 0.21 m)
MIN_PREPARE_Z = 0.30


def approach_direction(shoulder_h: np.ndarray, obj_h: np.ndarray, dip: float) -> np.ndarray:
    """Unit approach direction (3,) in H: horizontally from the shoulder towards the object,
    tilted ``dip`` below the horizontal [rad]."""
    rel = obj_h[:2] - shoulder_h[:2]
    u = rel / max(float(np.linalg.norm(rel)), 1e-6)
    return np.array([math.cos(dip) * u[0], math.cos(dip) * u[1], -math.sin(dip)])


class Gripper(MissionLeaf):
    """Command the pad opening; SUCCESS after ``close_time_s`` (the fingers are position
    servos with a force limit, so a closed gripper squeezes whatever is between the pads)."""

    def __init__(self, name: str, opening_m: float) -> None:
        super().__init__(name)
        self.opening = opening_m

    def update(self) -> Status:
        """Hold the opening; once closing, feed the expected payload's weight forward at WR.

        A person may let go of the bottle as soon as the pads squeeze it (a handover); without
        the feed-forward the soft Shelbow spring (50 N/m) would then sag ~0.1 m under its weight
        and the bottle would slip out of the pads.
        """
        self.owner.write(ReferencePart.GRIPPER, GripperReference(opening=self.opening))
        if self.opening <= 0.0 and self.elapsed >= 0.5 * self.ctx.params.close_time_s:
            arm: ArmReference = self.owner.read(ReferencePart.ARM)
            weight = np.array([0.0, 0.0, 9.81 * self.ctx.params.payload_kg])
            self.owner.write(ReferencePart.ARM, dataclasses.replace(arm, f_wr_h=weight))
        return Status.SUCCESS if self.elapsed >= self.ctx.params.close_time_s else Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Keep the gripper where it is (never let go of an object on pre-emption)."""
        self.owner.release(ReferencePart.GRIPPER)
        super().terminate(new_status)


class _PrepareLeaf(TargetLeaf):
    def prepare_wrist(self) -> np.ndarray:
        """Wrist point on the grasp approach line, ``camera_standoff`` short of the grasp pose.

        The paper lowers the wrist point to the object's height. Our arm sits on top of the
        trunk and a bottle on a stool is below the trunk top, so the wrist point would have to
        go into the trunk; instead it goes to where the final reach will put it, on the line
        through the object tilted ``grasp_dip_deg`` down, backed off so the camera keeps the
        object at a distance it can still see (IBVS stays on)."""
        p = self.ctx.params
        obj = self.object_h()
        u = approach_direction(self.ctx.arm.shoulder_b, obj, math.radians(p.grasp_dip_deg))
        wr = obj - (p.wr_to_ee + p.camera_standoff) * u
        wr[2] = max(wr[2], MIN_PREPARE_Z)
        self.write_arm(wr, WristMode.IBVS, speed=p.prepare_wr_speed)
        return wr


#: the prepared wrist point counts as reached within this distance [m] ...
PREPARE_TOL_M = 0.05
#: ... or, after PREPARE_PATIENCE_S [s], within this one [m]
PREPARE_LOOSE_TOL_M = 0.10
PREPARE_PATIENCE_S = 5.0


class WristToObjectHeight(_PrepareLeaf):
    """Wrist point down to the object's height and closer in; the base stands.

    When the Approach stopped with the object a few cm closer than usual (straight ahead,
    ~0.65 m from the shoulder), the elbow (J4) reaches its limit and the soft Shelbow spring
    holds the wrist 5-7 cm short of the prepared point for good (measured in ``sag_behind``);
    after :data:`PREPARE_PATIENCE_S` the looser tolerance accepts that, and the next leaves
    (walk into the workspace, pitch) go on from there.
    """

    def update(self) -> Status:
        """SUCCESS once there (held for the settle time)."""
        wr = self.prepare_wrist()
        self.stand()
        err = float(np.linalg.norm(self.ctx.p_wr_h - wr))
        tol = PREPARE_LOOSE_TOL_M if self.elapsed > PREPARE_PATIENCE_S else PREPARE_TOL_M
        return Status.SUCCESS if self.held_for(err < tol) else Status.RUNNING


class WalkIntoWorkspace(_PrepareLeaf):
    """Walk slowly towards the object until it is ``grasp_reach`` from the shoulder."""

    def update(self) -> Status:
        """SUCCESS once the object is in reach."""
        self.prepare_wrist()
        remaining = self.shoulder_distance() - self.ctx.params.grasp_reach
        if remaining <= 0.0:
            self.stand()
            return Status.SUCCESS
        yaw = self.ctx.base_pose()[1]
        speed = float(np.clip(remaining, 0.05, 0.15))
        self.trot(v_forward=speed, v_lateral=0.0, heading=yaw + self.bearing())
        return Status.RUNNING


class PitchToObject(_PrepareLeaf):
    """Pitch the base towards the object, θ = atan(z_so / x_so) (eq. 14, scaled and capped)."""

    def update(self) -> Status:
        """SUCCESS once the pitch is reached."""
        self.prepare_wrist()
        p = self.ctx.params
        rel = self.object_h() - self.ctx.arm.shoulder_b
        x_so = float(np.hypot(rel[0], rel[1]))
        pitch = grasp_pitch(np.array([x_so, 0.0, rel[2]]), p.pitch_gain, p.pitch_limit)
        self.stand()
        self.write_base(pitch=pitch)
        reached = abs(self.ctx.base_pitch() - pitch) < 0.03
        return Status.SUCCESS if self.held_for(reached) else Status.RUNNING


class ComputeGraspPose(TargetLeaf):
    """Freeze the grasp target (object position in the world) into ``pose``; SUCCESS at once."""

    def __init__(self, name: str, target: BlackboardRef, pose: BlackboardRef) -> None:
        super().__init__(name, target)
        self.pose = pose

    def update(self) -> Status:
        """Write the pose: the detected point moved onto the object's axis.

        The detector's 3D point lies on the visible surface (median depth under the mask), about
        ``(sqrt(3)/2) r`` in front of a cylinder's axis; the grasp centres the pads on the axis,
        so the point is pushed ``surface_to_axis`` further along the horizontal line of sight.
        """
        target = np.asarray(read_port(self.target), dtype=float).copy()
        p_base, _ = self.ctx.base_pose()
        sight = target[:2] - p_base[:2]
        target[:2] += (
            self.ctx.params.surface_to_axis * sight / max(float(np.linalg.norm(sight)), 1e-6)
        )
        self.pose.set(target)
        return Status.SUCCESS


class ReachGraspPose(MissionLeaf):
    """Open-loop reach (vision off) to the grasp pose: end-effector on the object, approaching
    along the line from the shoulder side tilted ``grasp_dip_deg`` down. The pose is computed
    once, from the object position frozen by ComputeGraspPose; the arm's REACH mode solves the
    arm joints for it once and follows a smooth path (vision is off: too close to see)."""

    def __init__(self, name: str, pose: BlackboardRef) -> None:
        super().__init__(name)
        self.pose = pose
        self._goal: tuple[np.ndarray, np.ndarray] | None = None
        self._heading = 0.0

    def update(self) -> Status:
        """Pre-grasp for the first half of the time budget, then the grasp pose."""
        ctx, p = self.ctx, self.ctx.params
        p_base, yaw = ctx.base_pose()
        obj = world_to_h(np.asarray(read_port(self.pose)), p_base, yaw)
        obj[2] -= p.grasp_below_centre
        u = approach_direction(ctx.arm.shoulder_b, obj, math.radians(p.grasp_dip_deg))
        if self._goal is None:  # the pose is planned once (the arm's REACH mode plans the path)
            self._goal = (obj - p.wr_to_ee * u, obj)
        wr, ee = self._goal
        self.write_arm(wr, WristMode.REACH, ee)
        self.write_base(v_forward=0.0, v_lateral=0.0, yaw_rate=0.0, heading=self._heading)
        on_target = np.linalg.norm(ctx.p_ee_h - ee) < p.reach_tol
        return Status.SUCCESS if on_target and self.elapsed > 1.0 else Status.RUNNING

    def initialise(self) -> None:
        """Forget the previous goal; hold the base heading where it is now.

        The goal is planned once, in H: a base still turning towards the heading the walk
        left behind would carry it away from the object (measured in ``sag_behind``: 0.076 rad
        of yaw during the reach, the pads 11 cm beside the bottle).
        """
        super().initialise()
        self._goal = None
        self._heading = self.ctx.base_pose()[1]

    def terminate(self, new_status: Status) -> None:
        """A reach halted while running (by its time limit) never got to the object: log the
        attempt as MISSED (GraspHeld logs the misses of reaches that got there)."""
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.ctx.events.record(self.ctx.now, GraspEvent.MISSED)
        super().terminate(new_status)


class PitchBase(MissionLeaf):
    """Command a base pitch; SUCCESS once reached."""

    def __init__(self, name: str, pitch_deg: float) -> None:
        super().__init__(name)
        self.pitch = math.radians(pitch_deg)

    def update(self) -> Status:
        """Hold the pitch."""
        self.write_base(pitch=self.pitch)
        reached = abs(self.ctx.base_pitch() - self.pitch) < 0.03
        return Status.SUCCESS if reached and self.elapsed > 0.5 else Status.RUNNING
