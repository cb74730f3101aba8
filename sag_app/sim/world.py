"""The MuJoCo world of a scenario: ``models/scene.xml`` (floor, lights, robot) plus props.

Props are small MJCF files in ``models/props/`` attached with :class:`mujoco.MjSpec`, so the
robot file itself stays self-contained for pinocchio. Their names are kept (``bottle``,
``stool``), so code finds them by name.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from sag_app.robot.model import SCENE_XML
from sag_app.scenario import WorldParams

PROPS_DIR = SCENE_XML.parent / "props"
STOOL_SEAT_HALF = 0.015  # half thickness of the seat [m]


def build_world(world: WorldParams, timestep_s: float) -> mujoco.MjModel:
    """Compile the scene with the scenario's props.

    Args:
        world: prop placement from the scenario.
        timestep_s: physics step [s].
    """
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    spec.option.timestep = timestep_s
    spec.visual.quality.offsamples = 0  # no multisampling: ~1.5x faster software rendering
    _set_floor_friction(spec, world.floor_friction)
    if world.stool.enabled:
        _add_stool(spec, world.stool.pos, world.stool.height)
    if world.bottle.enabled:
        x, y, z = world.bottle.pos
        if world.bottle.on_stool and world.stool.enabled:
            x, y = world.stool.pos
            z = world.stool.height + 1e-4
        _attach(spec, PROPS_DIR / "bottle.xml", "bottle", (x, y, z))
    return spec.compile()


def _set_floor_friction(spec: mujoco.MjSpec, friction: float) -> None:
    for geom in spec.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_PLANE:
            geom.friction[0] = friction


def _attach(spec: mujoco.MjSpec, path: Path, body: str, pos: tuple[float, float, float]) -> None:
    _attach_body(spec, mujoco.MjSpec.from_file(str(path)), body, pos)


def _attach_body(
    spec: mujoco.MjSpec, child: mujoco.MjSpec, body: str, pos: tuple[float, float, float]
) -> None:
    """Attach a prop's body at ``pos`` keeping its element names (bottle, bottle_body, ...)."""
    prefix = f"__{body}__"
    frame = spec.worldbody.add_frame(pos=list(pos))
    frame.attach_body(child.body(body), prefix, "")
    for element in (*spec.bodies, *spec.geoms, *spec.joints, *spec.sites):
        if element.name.startswith(prefix):
            element.name = element.name[len(prefix) :]


def _add_stool(spec: mujoco.MjSpec, xy: tuple[float, float], height: float) -> None:
    child = mujoco.MjSpec.from_file(str(PROPS_DIR / "stool.xml"))
    post_half = (height - 2 * STOOL_SEAT_HALF) / 2
    child.geom("stool_seat").pos = [0, 0, height - STOOL_SEAT_HALF]
    child.geom("stool_post").size[1] = post_half
    child.geom("stool_post").pos = [0, 0, post_half]
    _attach_body(spec, child, "stool", (xy[0], xy[1], 0.0))
