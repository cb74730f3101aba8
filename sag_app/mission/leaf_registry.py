"""The leaf IDs and ports that ``trees/sag.xml`` may use (its contract)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from typing import Any

from sag_app.mission.approach import AlignHeading, ObjectDetected, WalkToObject, WristToSearchCircle
from sag_app.mission.events import GraspEvent
from sag_app.mission.front_scan import FrontScan
from sag_app.mission.grasp import (
    ComputeGraspPose,
    Gripper,
    PitchBase,
    PitchToObject,
    ReachGraspPose,
    WalkIntoWorkspace,
    WristToObjectHeight,
)
from sag_app.mission.held import GraspHeld
from sag_app.mission.recover import BackOff, LookForObject
from sag_app.mission.safe_stop import GaitRunning
from sag_app.mission.search import ArmPosture, EndEffectorScan, Posture, Side, TurnBase, WristArc
from sag_app.mission.vantage import MoveToVantage
from sag_app.mission.way import LookAtTheWay, WaySeen
from sag_app.tree.ports import Port, PortDirection
from sag_app.tree.registry import LeafFactory, LeafKind, Registry


def _target(direction: PortDirection = PortDirection.IN) -> Port:
    return Port("target", object, direction=direction, description="object position, world [m]")


class _MissionRegistry(Registry):
    """The mission leaves take their scalar ports when they are built (only ``target`` and
    ``pose`` are read at run time): those ports are literal-only."""

    def register(
        self, node_id: str, factory: LeafFactory, ports: Iterable[Port] = (), **kwargs: Any
    ) -> None:
        """:meth:`Registry.register` with every literal-taking port made literal-only."""
        literal = tuple(replace(p, literal_only=True) if p.takes_literal else p for p in ports)
        super().register(node_id, factory, literal, **kwargs)


def build_registry() -> Registry:
    """A registry with every mission leaf."""
    r = _MissionRegistry()
    r.register(
        "ObjectDetected",
        ObjectDetected,
        (_target(PortDirection.OUT), Port("grace_msec", int, 0, low=0, high=10000)),
        kind=LeafKind.CONDITION,
        description="the object was seen recently; publishes its position",
    )
    r.register(
        "GaitRunning",
        GaitRunning,
        (),
        kind=LeafKind.CONDITION,
        description="the legs walk on command: no leg motor fell short (the torque monitor)",
    )
    r.register("ArmPosture", ArmPosture, (Port("posture", Posture),))
    r.register(
        "FrontScan",
        FrontScan,
        (),
        description="camera pan across the front, right first (ours; mission.front_pan_deg)",
    )
    r.register("WristArc", WristArc, (Port("to", Side),))
    r.register("EndEffectorScan", EndEffectorScan, (Port("at", Side),))
    r.register("TurnBase", TurnBase, (Port("angle_deg", float, low=-360.0, high=360.0),))
    r.register(
        "MoveToVantage",
        MoveToVantage,
        (
            Port("step_m", float, 1.5, low=0.2, high=5.0),
            Port("timeout_s", float, 12.0, low=1.0, high=120.0),
        ),  # fmt: skip
        description="after a full circle scanned: walk to a new vantage point the map leaves clear",
    )
    r.register("WristToSearchCircle", WristToSearchCircle, (_target(),))
    r.register(
        "AlignHeading", AlignHeading, (_target(), Port("tolerance_deg", float, low=0.1, high=45.0))
    )
    r.register(
        "WalkToObject", WalkToObject, (_target(), Port("distance_m", float, low=0.3, high=5.0))
    )
    r.register(
        "WaySeen",
        WaySeen,
        (),
        kind=LeafKind.CONDITION,
        description="no look at the floor ahead is needed before the walk",
    )
    r.register(
        "LookAtTheWay",
        LookAtTheWay,
        (),
        description="the camera looks at the floor the walk covers first until the map has seen it",
    )
    r.register("Gripper", Gripper, (Port("opening_m", float, low=0.0, high=0.085),))
    r.register("WristToObjectHeight", WristToObjectHeight, (_target(),))
    r.register("WalkIntoWorkspace", WalkIntoWorkspace, (_target(),))
    r.register("PitchToObject", PitchToObject, (_target(),))
    r.register(
        "ComputeGraspPose",
        ComputeGraspPose,
        (_target(), Port("pose", object, direction=PortDirection.OUT)),
    )
    r.register("ReachGraspPose", ReachGraspPose, (Port("pose", object),))
    r.register(
        "PitchBase",
        PitchBase,
        (
            Port("pitch_deg", float, low=-30.0, high=30.0),
            Port("keep_nose_up", bool, default=False),
        ),
    )
    r.register(
        "GraspHeld",
        GraspHeld,
        (Port("on_loss", GraspEvent, GraspEvent.DROPPED, description="missed | dropped"),),
        kind=LeafKind.CONDITION,
        description="the hand senses the object: fingers blocked, squeezing, the camera agrees",
    )
    r.register("BackOff", BackOff, (_target(),))
    r.register(
        "LookForObject",
        LookForObject,
        (
            _target(),
            Port(
                "return_to_sighting",
                bool,
                True,
                description="first return the wrist to its posture at the last centred sighting",
            ),
        ),
    )
    return r
