"""The Grasp's walk into the workspace ends at a table's edge: where the map's guard stands the
walk forward within the reach's slack of its goal, the walk is over; farther off, it waits."""

from __future__ import annotations

import numpy as np
from obstacle_maps import map_with_boxes
from py_trees.common import Status
from test_grasp_geometry import SHOULDER_B, P, Port, seen, state

from sag_app.control.references import References
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.geometry import grasp_distance
from sag_app.mission.grasp import WALK_STOOD_TOL_M, WalkIntoWorkspace, grasp_height
from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.params import ObstacleParams

P_OBST = ObstacleParams()


def _leaf(
    front_of_table: float | None, object_x: float
) -> tuple[WalkIntoWorkspace, MissionContext]:
    """The leaf, the robot at the origin facing +x, the object ``object_x`` [m] ahead at the
    shoulder's height, a table's mapped edge at ``front_of_table`` [m] (None: no table)."""
    geometry = ArmGeometry(SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(P, geometry)
    base_x = 0.0
    if front_of_table is None:
        ctx.obstacles = ObstacleMap(P_OBST)
    else:
        ctx.obstacles = map_with_boxes((1.0 + 1e-9, 1.6, -0.9, 0.9))
        base_x = 1.0 - front_of_table
    ctx.state = state(0.0, moving=False)
    ctx.state.q[0] = base_x
    target = np.array([base_x + object_x, 0.0, 0.5 + SHOULDER_B[2]])
    ctx.tracker.update(seen(0.0, tuple(target)))
    leaf = WalkIntoWorkspace("walk_into_workspace", Port(target))  # type: ignore[arg-type]
    leaf.setup(mission=ctx, refs=References())
    leaf.initialise()
    return leaf, ctx


def _goal(leaf: WalkIntoWorkspace, ctx: MissionContext) -> float:
    """The walk's goal distance shoulder -> object [m], as the leaf computes it."""
    z_obj = grasp_height(ctx, float(leaf.object_h()[2]), float(ctx.base_pose()[0][2]))
    assert leaf.low_grasp() is None
    return grasp_distance(SHOULDER_B, z_obj, P.wr_to_ee, P.grasp_wr_reach, P.pitch_gain,
                          P.pitch_limit)  # fmt: skip


def test_the_walk_in_ends_where_the_guard_stands_it_within_the_reach_slack() -> None:
    probe, ctx = _leaf(None, 1.0)
    ahead = SHOULDER_B[0] + _goal(probe, ctx)  # the object's distance from the base at the goal
    # without a table, 8 cm short of its goal, the robot walks in
    free, _ = _leaf(None, ahead + 0.08)
    assert free.update() == Status.RUNNING
    # a table's edge 3 mm beyond the footprint's margin (the guard's front sample): the guard
    # stands the walk forward at every speed it tries
    edge = float(ObstacleMap(P_OBST)._footprint[0].max()) + 0.003
    near, ctx = _leaf(edge, ahead + 0.08)
    assert ctx.clear_walk(0.08, 0.0, count=False) == (0.0, 0.0)
    assert near.update() == Status.SUCCESS  # within the reach's slack: as near as it gets
    # the object farther in than the slack: the walk waits (the Grasp's time limit decides)
    far, _ = _leaf(edge, ahead + WALK_STOOD_TOL_M + 0.05)
    assert far.update() == Status.RUNNING
