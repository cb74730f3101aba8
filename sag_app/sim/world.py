"""The MuJoCo world of a scenario: ``models/scene.xml`` (floor, lights, robot) plus props.

Props are small MJCF files in ``models/props/`` attached with :class:`mujoco.MjSpec`, so the
robot file itself stays self-contained for pinocchio. Their names are kept (``bottle``,
``stool``; the second stool's start with ``stool2``), so code finds them by name. Obstacles
(``world.obstacles``) are made here, after every prop: a body and a geom named after each, and
a free joint of that name for one with a mass. The graspable objects (``world.objects``,
:mod:`sag_app.sim.objects`) come last.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import mujoco

from sag_app.robot.frames import quat_of_yaw
from sag_app.robot.model import SCENE_XML
from sag_app.sim.fault_params import FaultKind, FaultSpec
from sag_app.sim.footprint import Rect
from sag_app.sim.objects import BOTTLE_BODY, add_object
from sag_app.sim.obstacle_params import ObstacleSpec
from sag_app.sim.params import PersonParams, WorldParams
from sag_app.sim.supports import support_top_m

PROPS_DIR = SCENE_XML.parent / "props"
STOOL_SEAT_HALF = 0.015  # half thickness of the seat [m]
BOTTLE_GRIP_HEIGHT = 0.17  # a held bottle hangs this far below the hand (body frame) [m]
SECOND_STOOL = "stool2"  # body name of ``world.second_stool``
#: the camera views' clipping planes [m], whatever the world's size. MuJoCo scales
#: ``<visual><map znear zfar>`` by ``stat.extent``, which grows with the props' spread: with
#: two people 5 m away the near plane moved from 2.9 cm (sag_bottle) to 7.1 cm and clipped the
#: front of a bottle held between the pads (4-5 cm from the camera), so the grasp check saw
#: only its two edges and let a held bottle go.
CAMERA_NEAR_M = 0.01
CAMERA_FAR_M = 50.0
PATCH_HALF_THICKNESS = 0.0005  # a slip patch's pad: 1 mm on the floor [m]


def build_world(
    world: WorldParams, timestep_s: float, faults: Sequence[FaultSpec] = ()
) -> mujoco.MjModel:
    """Compile the scene with the scenario's props.

    Args:
        world: prop placement from the scenario.
        timestep_s: physics step [s].
        faults: the scenario's faults; each ``slip_patch`` adds its pad.
    """
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    spec.option.timestep = timestep_s
    spec.visual.quality.offsamples = 0  # no multisampling: ~1.5x faster software rendering
    _set_floor_friction(spec, world.floor_friction)
    patches = [f for f in faults if f.kind is FaultKind.SLIP_PATCH]
    for number, patch in enumerate(patches):
        _add_patch(spec, patch, number, world.floor_friction)
    if world.stool.enabled:
        _add_stool(spec, world.stool.pos, world.stool.height)
    if world.second_stool.enabled:
        _add_stool(spec, world.second_stool.pos, world.second_stool.height, SECOND_STOOL)
    for person in world.people:
        _add_person(spec, person)
    if world.bottle.enabled:
        _attach(spec, PROPS_DIR / "bottle.xml", BOTTLE_BODY, bottle_start(world))
        for person in world.people:
            _add_grip(spec, person.name, active=world.bottle.held_by == person.name)
    for obstacle in world.obstacles:  # after the props: their ids do not move
        _add_obstacle(spec, obstacle)
    for obj in world.objects:  # last
        add_object(spec, obj, support_top_m(world, obj.support))
    model = spec.compile()
    model.vis.map.znear = CAMERA_NEAR_M / model.stat.extent
    model.vis.map.zfar = CAMERA_FAR_M / model.stat.extent
    return model


def bottle_start(world: WorldParams) -> tuple[float, float, float]:
    """Where the bottle's body frame (centre of its bottom) starts [m]."""
    if world.bottle.held_by is not None:
        hand = next(p.hand for p in world.people if p.name == world.bottle.held_by)
        return (hand[0], hand[1], hand[2] - BOTTLE_GRIP_HEIGHT)
    if world.bottle.on_stool and world.stool.enabled:
        return (*world.stool.pos, world.stool.height + 1e-4)
    return world.bottle.pos


def grip_name(person: str) -> str:
    """Name of the weld equality by which ``person`` holds the bottle."""
    return f"{person}_grip"


def _add_person(spec: mujoco.MjSpec, person: PersonParams) -> None:
    child = mujoco.MjSpec.from_file(str(PROPS_DIR / "person.xml"))
    _attach_body(spec, child, "person", (*person.pos, 0.0), rename=person.name)
    _attach_body(spec, child, "hand", person.hand, rename=f"{person.name}_hand")


def _add_grip(spec: mujoco.MjSpec, person: str, *, active: bool) -> None:
    """Weld between the person's hand and the bottle; its relative pose is set when it closes."""
    eq = spec.add_equality()
    eq.name = grip_name(person)
    eq.type = mujoco.mjtEq.mjEQ_WELD
    eq.objtype = mujoco.mjtObj.mjOBJ_BODY
    eq.name1 = f"{person}_hand"
    eq.name2 = BOTTLE_BODY
    eq.active = active
    # anchor (3), pose of the bottle in the hand frame (3 + quat 4), torque scale
    eq.data[0:11] = [0, 0, 0, 0, 0, -BOTTLE_GRIP_HEIGHT, 1, 0, 0, 0, 1]


def _set_floor_friction(spec: mujoco.MjSpec, friction: float) -> None:
    for geom in spec.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_PLANE:
            geom.friction[0] = friction


def patch_name(number: int) -> str:
    """Geom name of the scenario's ``number``-th slip patch."""
    return f"slip_patch{number}"


def _add_patch(spec: mujoco.MjSpec, patch: FaultSpec, number: int, friction: float) -> None:
    """A thin pad on the floor, dry (the floor's friction) until its fault makes it slippery."""
    geom = spec.worldbody.add_geom()
    geom.name = patch_name(number)
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    geom.size = [*patch.half_size_m, PATCH_HALF_THICKNESS]
    geom.pos = [*patch.center_m, PATCH_HALF_THICKNESS]
    geom.friction = [friction, 0.005, 0.0001]
    geom.priority = 1  # its friction, not the foot's, is the contact's
    geom.rgba = [0.3, 0.6, 0.9, 0.5]


def _attach(spec: mujoco.MjSpec, path: Path, body: str, pos: tuple[float, float, float]) -> None:
    _attach_body(spec, mujoco.MjSpec.from_file(str(path)), body, pos)


def _attach_body(
    spec: mujoco.MjSpec,
    child: mujoco.MjSpec,
    body: str,
    pos: tuple[float, float, float],
    rename: str | None = None,
) -> None:
    """Attach a prop's body at ``pos``, keeping its element names or renaming its prefix.

    With ``rename``, names that start with ``body`` start with ``rename`` instead
    (``person_torso`` → ``alice_torso``).
    """
    prefix = f"__{body}__"
    frame = spec.worldbody.add_frame(pos=list(pos))
    frame.attach_body(child.body(body), prefix, "")
    for element in (*spec.bodies, *spec.geoms, *spec.joints, *spec.sites):
        if element.name.startswith(prefix):
            name = element.name[len(prefix) :]
            if rename is not None and name.startswith(body):
                name = rename + name[len(body) :]
            element.name = name


def _add_stool(
    spec: mujoco.MjSpec, xy: tuple[float, float], height: float, name: str = "stool"
) -> None:
    child = mujoco.MjSpec.from_file(str(PROPS_DIR / "stool.xml"))
    post_half = (height - 2 * STOOL_SEAT_HALF) / 2
    child.geom("stool_seat").pos = [0, 0, height - STOOL_SEAT_HALF]
    child.geom("stool_post").size[1] = post_half
    child.geom("stool_post").pos = [0, 0, post_half]
    _attach_body(
        spec, child, "stool", (xy[0], xy[1], 0.0), rename=None if name == "stool" else name
    )


def _add_obstacle(spec: mujoco.MjSpec, obstacle: ObstacleSpec) -> None:
    """A box (box, wall) or cylinder standing on the floor; free when it has a mass.

    The body frame is on the floor at the footprint's centre, turned by its yaw; the geom's
    friction is its contacts' (``priority`` over the floor's and the feet's).
    """
    fp = obstacle.footprint()
    yaw = fp.yaw if isinstance(fp, Rect) else 0.0
    quat = quat_of_yaw(yaw)
    body = spec.worldbody.add_body(name=obstacle.name, pos=[*fp.centre, 0.0], quat=quat)
    geom = body.add_geom(name=obstacle.name)
    half_height = obstacle.top_m / 2
    if isinstance(fp, Rect):
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [*fp.half, half_height]
    else:
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [fp.radius, half_height, 0.0]
    geom.pos = [0.0, 0.0, half_height]
    geom.rgba = [*obstacle.colour, 1.0]
    geom.friction = [obstacle.friction, 0.005, 0.0001]
    geom.priority = 1
    if obstacle.mass is not None:
        body.add_freejoint(name=obstacle.name)
        geom.mass = obstacle.mass  # the inertia follows from the shape
