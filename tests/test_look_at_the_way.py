"""The look at the way before the Approach walks it: the map's seen cells, when the look is
needed (a new heading or a mapped obstacle near, the way's floor unseen), and the look itself
(the camera pointed at the floor ahead, point after point, until the map has seen it)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from py_trees.common import Status
from test_grasp_geometry import SHOULDER_B, P, state
from test_obstacle_map import _box_points, _floor_points, _to_base

from sag_app.control.references import References, WristMode
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.params import ObstacleParams
from sag_app.mission.way import LOOK_POINTS_B, POINT_MAX_S, LookAtTheWay, WaySeen


def _ctx(look: bool = True) -> MissionContext:
    geometry = ArmGeometry(SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(dataclasses.replace(P, look_at_the_way=look), geometry)
    ctx.state = state(0.0, moving=False)  # the base at the origin, facing +x
    ctx.obstacles = ObstacleMap(ObstacleParams())
    ctx.way_yaws.append(0.0)
    return ctx


def _see_floor(ctx: MissionContext, centre: tuple[float, float], half: float) -> None:
    assert ctx.obstacles is not None and ctx.state is not None
    pts = _floor_points(centre, half)
    ctx.obstacles.insert(_to_base(pts, ctx.state), ctx.state)


def test_the_map_tells_seen_floor_from_unknown_floor() -> None:
    ctx = _ctx()
    grid = ctx.obstacles
    assert grid is not None
    probe = np.array([[1.0, 0.0], [3.0, 0.0]])
    assert grid.seen_fraction(probe) == 0.0
    _see_floor(ctx, (1.0, 0.0), 0.3)  # free floor is seen (no evidence, but known)
    assert grid.seen_fraction(probe) == 0.5
    assert not grid.occupied.any()
    assert grid.seen_fraction(np.array([[99.0, 0.0]])) == 0.0  # off the grid: not seen
    assert grid.seen_fraction(np.zeros((0, 2))) == 1.0


def test_an_obstacle_near_counts_but_not_the_targets_support() -> None:
    ctx = _ctx()
    grid = ctx.obstacles
    assert grid is not None and ctx.state is not None
    box = _to_base(_box_points((1.5, 0.5), 0.15, 0.5), ctx.state)
    for _ in range(2):
        grid.insert(box, ctx.state)
    assert grid.occupied_within(np.zeros(2), 2.0)
    assert not grid.occupied_within(np.zeros(2), 1.2)
    assert not grid.occupied_within(np.zeros(2), 2.0, target_w=np.array([1.5, 0.5, 0.5]))


def _way_seen(ctx: MissionContext) -> Status:
    leaf = WaySeen("way_seen")
    leaf.setup(mission=ctx, refs=References())
    leaf.tick_once()
    return leaf.status


def test_the_look_is_needed_after_a_turn_to_a_new_heading_until_the_floor_is_seen() -> None:
    ctx = _ctx()
    assert _way_seen(ctx) == Status.SUCCESS  # the start's heading, nothing mapped near
    ctx.way_yaws[:] = [math.radians(90.0)]  # the robot has turned 90 deg since it looked
    assert _way_seen(ctx) == Status.FAILURE
    _see_floor(ctx, (1.1, 0.0), 1.0)
    assert _way_seen(ctx) == Status.SUCCESS
    assert _way_seen(_ctx(look=False)) == Status.SUCCESS  # the paper's profile: never


def test_the_look_is_needed_near_a_mapped_obstacle_on_the_start_heading() -> None:
    ctx = _ctx()
    assert ctx.obstacles is not None and ctx.state is not None
    box = _to_base(_box_points((1.6, -0.9), 0.2, 0.6), ctx.state)
    for _ in range(2):
        ctx.obstacles.insert(box, ctx.state)
    assert _way_seen(ctx) == Status.FAILURE
    ctx.tracker.p_w = np.array([1.6, -0.9, 0.6])  # it is the target's support: left out
    assert _way_seen(ctx) == Status.SUCCESS


def test_the_look_points_the_camera_at_the_floor_ahead_until_the_map_has_seen_it() -> None:
    ctx = _ctx()
    refs = References()
    leaf = LookAtTheWay("look_at_floor_ahead")
    leaf.setup(mission=ctx, refs=refs)
    leaf.initialise()
    looked: list[tuple[float, float]] = []
    t = 0.0
    while leaf.status != Status.SUCCESS and t < 10.0:
        t += 0.02
        ctx.state = state(t, moving=False)
        leaf.tick_once()
        if leaf.status == Status.RUNNING:
            assert refs.arm.wrist_mode is WristMode.LOOK
            assert refs.base.v_forward == 0.0 and refs.base.yaw_rate == 0.0
            at = (round(float(refs.arm.look_w[0]), 2), round(float(refs.arm.look_w[1]), 2))
            np.testing.assert_allclose(refs.arm.look_w[2], LOOK_POINTS_B[0][2])  # the floor's
            if not looked or looked[-1] != at:
                looked.append(at)
                if len(looked) == 2:  # the camera at the second point sees the whole way
                    _see_floor(ctx, (1.1, 0.0), 1.0)
    assert leaf.status == Status.SUCCESS
    first, second = (tuple(round(c, 2) for c in p[:2]) for p in LOOK_POINTS_B[:2])
    assert looked == [first, second]
    assert POINT_MAX_S <= t < 2.0 * POINT_MAX_S + 0.5  # the first point took its time
    assert ctx.way_yaws[-1] == 0.0  # its heading is one looked along now


def test_no_look_while_the_object_moves() -> None:
    """A turn to a new heading with the way unseen, but the object's estimate has moved 0.3 m
    in the last 0.3 s (a bottle in flight): the camera stays on it, no look."""
    from sag_app.vision.detector import Detection, DetectionStatus

    ctx = _ctx()
    ctx.way_yaws[:] = [math.radians(90.0)]
    for t, x in ((0.7, 2.0), (0.8, 2.0)):
        ctx.tracker.update(Detection(t, DetectionStatus.OK, p_w=np.array([x, 0.0, 1.0])))
    ctx.state = state(0.8, moving=False)
    assert not ctx.tracker.moved(0.8, 0.5, 0.15)
    assert _way_seen(ctx) == Status.FAILURE  # still: look
    for t, x in ((0.9, 2.3), (1.0, 2.6)):
        ctx.tracker.update(Detection(t, DetectionStatus.OK, p_w=np.array([x, 0.0, 1.0])))
    ctx.state = state(1.0, moving=False)
    assert ctx.tracker.moved(1.0, 0.5, 0.15)
    assert _way_seen(ctx) == Status.SUCCESS  # moving: no look
    assert not ctx.tracker.moved(3.0, 0.5, 0.15)  # nothing newer than 0.5 s before
