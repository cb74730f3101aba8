"""The world's graspable objects (``[[world.objects]]``) as MuJoCo bodies, and the target's body.

Each object is a free body named after it, its frame at the centre of its bottom face (z up),
resting on its support's top; its geoms are ``<name>_body`` (and ``<name>_neck`` of a bottle,
``<name>_handle`` of a mug), with the object's colour and friction (``condim`` 4, the
bottle's torsional and rolling friction). The mass is spread over the geoms by volume, so the
inertia is the shape's.
"""

from __future__ import annotations

import math

import mujoco

from sag_app.robot.frames import quat_of_yaw
from sag_app.sim.object_params import (
    GRASP_WIDTH_MAX_M,
    GRIPPER_STROKE_M,
    MUG_HANDLE_M,
    Colour,
    ObjectKind,
    ObjectSpec,
    TargetParams,
)
from sag_app.sim.params import WorldParams

#: the body name of ``world.bottle`` (models/props/bottle.xml)
BOTTLE_BODY = "bottle"
#: a bottle's body and neck as fractions of its diameter and height (models/props/bottle.xml)
NECK_RADIUS_FRACTION = 0.016 / 0.07
NECK_HEIGHT_FRACTION = 0.045 / 0.235
REST_GAP_M = 1e-4  # an object starts this far above its support


def matching(world: WorldParams, target: TargetParams) -> list[str]:
    """The body names of the world's objects that are what the task asks for."""
    bottle = target.kind is ObjectKind.BOTTLE and target.colour is Colour.BLUE
    found = [BOTTLE_BODY] if world.bottle.enabled and bottle else []
    return found + [o.name for o in world.objects if o.matches(target)]


def target_body(world: WorldParams, target: TargetParams) -> str:
    """The MuJoCo body name of the object the task asks for (ground truth: metrics only).

    :func:`target_problem` (a scenario's check) makes sure there is exactly one:
    ``world.bottle`` (a blue bottle) or one of ``world.objects``.
    """
    return matching(world, target)[0]


def target_problem(world: WorldParams, target: TargetParams) -> str | None:
    """Why the world does not hold the one target the task names, None when it does.

    The target must be exactly one object (not several: the task would not say which), fit
    the gripper's stroke with its margin, and be ``world.bottle`` where people hold, throw
    or relocate it. A world with nothing to grasp (``world.bottle`` off, no objects) needs
    no target (the locomotion and settling scenarios).
    """
    if not world.bottle.enabled and not world.objects:
        return None
    want = f"a {target.colour.value} {target.kind.value}"
    found = matching(world, target)
    listed = ", ".join(
        (["world.bottle (a blue bottle)"] if world.bottle.enabled else [])
        + [f"{o.name!r} (a {o.colour.value} {o.kind.value})" for o in world.objects]
    )
    if not found:
        return f"key 'target': no object in the world is {want}; it has {listed}"
    if len(found) > 1:
        return f"key 'target': {len(found)} objects are {want} ({', '.join(found)}); keep one"
    obj = next((o for o in world.objects if o.name == found[0]), None)
    if obj is not None and obj.grasp_width_m > GRASP_WIDTH_MAX_M:
        return (
            f"key 'target': {obj.name!r} is {obj.grasp_width_m:g} m wide; the gripper closes "
            f"on at most {GRASP_WIDTH_MAX_M:g} m ({GRIPPER_STROKE_M:g} m stroke less the margin)"
        )
    busy = world.people and (world.bottle.held_by or world.throw.enabled or world.relocate.enabled)
    if busy and found[0] != BOTTLE_BODY:
        return "key 'target': people hold, throw or relocate world.bottle; it must be the target"
    return None


def add_object(spec: mujoco.MjSpec, obj: ObjectSpec, support_top_m: float) -> None:
    """Add ``obj`` standing on a support whose top is ``support_top_m`` above the floor."""
    quat = quat_of_yaw(obj.yaw)
    pos = [*obj.pos, support_top_m + REST_GAP_M]
    body = spec.worldbody.add_body(name=obj.name, pos=pos, quat=quat)
    body.add_freejoint(name=obj.name)
    parts = _parts(obj)
    volume = sum(v for _, _, _, _, v in parts)
    for suffix, kind, size, centre, v in parts:
        geom = body.add_geom(name=f"{obj.name}_{suffix}", type=kind, size=size, pos=centre)
        geom.rgba = [*obj.colour.rgb, 1.0]
        geom.friction = [obj.friction, 0.02, 0.002]
        geom.condim = 4
        geom.mass = float(obj.mass or 0.0) * v / volume


_Part = tuple[str, mujoco.mjtGeom, list[float], list[float], float]


def _parts(obj: ObjectSpec) -> list[_Part]:
    """(suffix, geom type, size, centre, volume) of each geom."""
    cyl = mujoco.mjtGeom.mjGEOM_CYLINDER
    box = mujoco.mjtGeom.mjGEOM_BOX
    d = obj.dims
    if obj.kind is ObjectKind.BOX:
        hx, hy, hz = d[0] / 2, d[1] / 2, d[2] / 2
        return [("body", box, [hx, hy, hz], [0.0, 0.0, hz], 8 * hx * hy * hz)]
    r, h = d[0] / 2, d[1]
    if obj.kind is ObjectKind.BOTTLE:
        neck_h, neck_r = NECK_HEIGHT_FRACTION * h, NECK_RADIUS_FRACTION * d[0]
        body_h = h - neck_h
        return [
            ("body", cyl, [r, body_h / 2, 0.0], [0.0, 0.0, body_h / 2], _cyl(r, body_h)),
            ("neck", cyl, [neck_r, neck_h / 2, 0.0], [0.0, 0.0, h - neck_h / 2],
             _cyl(neck_r, neck_h)),
        ]  # fmt: skip
    parts: list[_Part] = [("body", cyl, [r, h / 2, 0.0], [0.0, 0.0, h / 2], _cyl(r, h))]
    if obj.kind is ObjectKind.MUG:
        out, thick, tall = MUG_HANDLE_M
        half = [out / 2, thick / 2, tall / 2]
        parts.append(("handle", box, half, [r + out / 2, 0.0, h / 2], out * thick * tall))
    return parts


def _cyl(r: float, h: float) -> float:
    return math.pi * r * r * h
