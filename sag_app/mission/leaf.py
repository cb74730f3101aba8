"""The base class of mission leaves: handles from ``setup()``, reference writes, safe release.

A leaf only *writes references* (the py_trees action contract: ``update()`` checks progress and
returns a status, it never computes torques). It writes the parts it drives in every
``update()`` and, when it stops, releases only the parts it still owns, leaving a safe value
(base: stop walking; arm and gripper: keep the last reference).
"""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
import py_trees
from py_trees.common import Status

from sag_app.control.references import ArmReference, BaseReference, GaitMode, WristMode
from sag_app.mission.context import MissionContext
from sag_app.mission.reference_owner import ReferenceOwner, ReferencePart
from sag_app.robot.frames import h_to_world

FloatArray = np.ndarray


class MissionLeaf(py_trees.behaviour.Behaviour):
    """A leaf with a :class:`MissionContext`, a clock and a :class:`ReferenceOwner`."""

    def __init__(self, name: str) -> None:
        super().__init__(name=name)
        self.owner = ReferenceOwner(name)
        self._ctx: MissionContext | None = None
        self.t_start = 0.0

    @property
    def ctx(self) -> MissionContext:
        """The mission context (from ``setup(mission=...)``)."""
        if self._ctx is None:
            raise RuntimeError(f"{self.name}: setup(mission=..., refs=...) was not called")
        return self._ctx

    def setup(self, **kwargs: typing.Any) -> None:
        """Take ``mission`` and ``refs`` from the tree's setup handles."""
        self._ctx = kwargs.get("mission", self._ctx)
        refs = kwargs.get("refs")
        if refs is not None:
            self.owner.bind(refs)

    def initialise(self) -> None:
        """Remember when this run of the leaf started."""
        self.t_start = self.ctx.now

    @property
    def elapsed(self) -> float:
        """Sim time since :meth:`initialise` [s]."""
        return self.ctx.now - self.t_start

    def terminate(self, new_status: Status) -> None:
        """On pre-emption or completion, stop the base if this leaf still drives it."""
        if self.owner.owns(ReferencePart.BASE):
            base = self.owner.read(ReferencePart.BASE)
            halt = dataclasses.replace(base, v_forward=0.0, v_lateral=0.0, yaw_rate=0.0)
            self.owner.release(ReferencePart.BASE, fallback=halt)
        self.owner.release(ReferencePart.ARM)
        self.owner.release(ReferencePart.GRIPPER)
        del new_status

    # --- writing references -------------------------------------------------------------
    def write_base(self, **changes: typing.Any) -> None:
        """Replace fields of the current base reference."""
        base: BaseReference = self.owner.read(ReferencePart.BASE)
        self.owner.write(ReferencePart.BASE, dataclasses.replace(base, **changes))

    def write_arm(
        self,
        p_wr_h: FloatArray,
        mode: WristMode,
        p_ee_h: FloatArray | None = None,
        q_wr_d: FloatArray | None = None,
        speed: float | None = None,
        f_ee_h: FloatArray | None = None,
        look_w: FloatArray | None = None,
    ) -> None:
        """Wrist point and wrist law; in IBVS and LOOK mode the wrist joint references are the
        visual-servo layer's (LOOK at ``look_w``, a world point), in every other mode
        ``q_wr_d`` (HOLD target, CARTESIAN null-space posture) may be given."""
        arm: ArmReference = self.owner.read(ReferencePart.ARM)
        changes: dict[str, typing.Any] = {"p_wr_h": self._wr_reference(p_wr_h, mode, speed)}
        changes["v_wr_h"] = np.zeros(3)
        changes["wrist_mode"] = mode
        if p_ee_h is not None:
            changes["p_ee_h"] = np.array(p_ee_h, dtype=float)
            changes["v_ee_h"] = np.zeros(3)
        if q_wr_d is not None:
            changes["q_wr_d"] = np.array(q_wr_d, dtype=float)
            changes["qd_wr_d"] = np.zeros(3)
        changes["f_ee_h"] = np.zeros(3) if f_ee_h is None else np.array(f_ee_h, dtype=float)
        if look_w is not None:
            changes["look_w"] = np.array(look_w, dtype=float)
        self.owner.write(ReferencePart.ARM, dataclasses.replace(arm, **changes))

    def _wr_reference(self, p_wr_h: FloatArray, mode: WristMode, speed: float | None) -> FloatArray:
        """Rate-limited wrist point, except for REACH, which plans its own smooth path from the
        exact grasp pose (and needs |EE - WR| to be the wrist length)."""
        if mode is WristMode.REACH:
            self.ctx.reset_wr_shaper()
            return np.array(p_wr_h, dtype=float)
        return self.ctx.shape_wr(p_wr_h, speed)

    def write_look(self, p_wr_h: FloatArray, look_h: FloatArray) -> None:
        """Wrist point ``p_wr_h`` and the camera pointed at ``look_h`` (both in H) by the
        look-at servo (wrist joint impedance, eq. 8)."""
        p_base, yaw = self.ctx.base_pose()
        look_w = h_to_world(np.asarray(look_h, dtype=float), p_base, yaw)
        self.write_arm(p_wr_h, WristMode.LOOK, look_w=look_w)

    def stand(self) -> None:
        """Stop walking, keep the gait (the gait scheduler stands at the end of a cycle)."""
        self.write_base(v_forward=0.0, v_lateral=0.0, yaw_rate=0.0)

    def walk_stood(self, v_forward: float, dock: bool = False) -> bool:
        """Whether the map's guard would stand a walk forward at ``v_forward`` [m/s] as
        :meth:`trot` commands it (slowed by ``ctx.motion_scale``; ``dock`` as there); only
        asked, nothing is counted."""
        scaled = v_forward * self.ctx.motion_scale
        return self.ctx.clear_walk(scaled, 0.0, count=False, dock=dock) == (0.0, 0.0)

    def trot(self, dock: bool = False, **changes: typing.Any) -> None:
        """Trot with the given velocity / heading fields; a turn in place held, the base
        stepping away instead, where it would sweep the body over a mapped obstacle
        (:meth:`MissionContext.held_turn`); the walk's velocity slowed where it would take the
        body into one (:meth:`MissionContext.clear_walk`; ``dock``: the guard's footprint
        with the body's own front), and the walk and turn slowed while the wrist cannot keep
        up (``ctx.motion_scale``)."""
        scale = self.ctx.motion_scale
        if changes.get("heading") is not None and not changes.get("v_forward") \
                and not changes.get("v_lateral"):  # fmt: skip
            held = self.ctx.held_turn(changes["heading"])
            if held is not None:
                changes["heading"], changes["v_forward"], changes["v_lateral"] = held
        if "v_forward" in changes or "v_lateral" in changes:
            base: BaseReference = self.owner.read(ReferencePart.BASE)
            v_f = changes.get("v_forward", base.v_forward)
            v_l = changes.get("v_lateral", base.v_lateral)
            changes["v_forward"], changes["v_lateral"] = self.ctx.clear_walk(
                v_f * scale, v_l * scale, dock=dock
            )
        self.write_base(gait=GaitMode.TROT, turn_scale=scale, **changes)
