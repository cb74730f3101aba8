"""Where the world's objects stand (``world.objects``): their supports and the checks.

A support is the floor, the stool (``world.stool``) or the top of a box or cylinder obstacle
(a table, a shelf: an obstacle as tall as its top). An object stands within its support's top,
apart from every other object; one on the floor stays clear of the obstacles and of what the
world keeps clear (the robot's start, the stools, the people).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sag_app.errors import ConfigError
from sag_app.sim.element_names import name_collision
from sag_app.sim.footprint import Disc, Footprint, overlap
from sag_app.sim.object_params import FLOOR, STOOL, ObjectSpec, inside
from sag_app.sim.obstacle_params import ObstacleKind

if TYPE_CHECKING:
    from sag_app.sim.params import WorldParams

BOTTLE_RADIUS_M = 0.035  # world.bottle (models/props/bottle.xml)
STOOL_SEAT_RADIUS_M = 0.17  # models/props/stool.xml


def check_objects(world: WorldParams) -> None:
    """Raise :class:`ConfigError` for an object whose name collides with a person's, an
    obstacle's or an earlier object's, whose support is not there or does not hold it, or
    that overlaps another object (``world.bottle`` included)."""
    taken = [p.name for p in world.people] + [o.name for o in world.obstacles]
    for i, obj in enumerate(world.objects):
        others = taken + [o.name for o in world.objects[:i]]
        clash = name_collision(obj.name, others) or next(
            (o for o in others if name_collision(o, [obj.name])), None
        )
        if clash is not None:
            raise ConfigError(f"objects[{i}] {obj.name!r}: its name collides with {clash!r}")
        _check_support(world, i, obj)
    placed = [(f"objects[{i}] {o.name!r}", o.footprint()) for i, o in enumerate(world.objects)]
    if world.bottle.enabled and world.bottle.held_by is None:
        on_stool = world.bottle.on_stool and world.stool.enabled
        xy = world.stool.pos if on_stool else world.bottle.pos[:2]
        placed.append(("world.bottle", Disc((xy[0], xy[1]), BOTTLE_RADIUS_M)))
    for i, (what, fp) in enumerate(placed):
        for other, fp2 in placed[i + 1 :]:
            if overlap(fp, fp2):
                raise ConfigError(f"{what} overlaps {other}; objects stand apart")


def _check_support(world: WorldParams, i: int, obj: ObjectSpec) -> None:
    where = f"objects[{i}] {obj.name!r}"
    fp = obj.footprint()
    if obj.support == FLOOR:
        clear = dict(world.keep_clear())
        clear.update({f"obstacle {o.name!r}": o.footprint() for o in world.obstacles})
        hit = next((k for k, other in clear.items() if overlap(fp, other)), None)
        if hit is not None:
            raise ConfigError(f"{where} on the floor overlaps {hit}; stand it on it or beside it")
        return
    top = support_footprint(world, obj.support)
    if top is None:
        valid = [FLOOR, *([STOOL] if world.stool.enabled else []), *tops(world)]
        raise ConfigError(f"{where}: support {obj.support!r} is not one of {valid}")
    if not inside(fp, top):
        raise ConfigError(
            f"{where} at {list(obj.pos)} is not within the top of its support {obj.support!r}"
        )


def tops(world: WorldParams) -> list[str]:
    """The obstacles an object may stand on: boxes and cylinders, not walls."""
    return [o.name for o in world.obstacles if o.kind is not ObstacleKind.WALL]


def support_footprint(world: WorldParams, support: str) -> Footprint | None:
    """The top of a support other than the floor, on the floor plan (None: no such support)."""
    if support == STOOL:
        return Disc(world.stool.pos, STOOL_SEAT_RADIUS_M) if world.stool.enabled else None
    obstacle = next((o for o in world.obstacles if o.name == support), None)
    if obstacle is None or obstacle.kind is ObstacleKind.WALL:
        return None
    return obstacle.footprint()


def support_top_m(world: WorldParams, support: str) -> float:
    """How high a support's top is above the floor [m]."""
    if support == FLOOR:
        return 0.0
    if support == STOOL:
        return world.stool.height
    return next(o.top_m for o in world.obstacles if o.name == support)
