"""The Grasp's walk into the workspace ends at a table's edge: where the map's guard stands the
walk forward within the reach's slack of its goal, the walk is over; farther off, it waits. So
does a walk back stood by something behind the robot, while the arm is not folded."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from obstacle_maps import map_with_boxes
from py_trees.common import Status
from test_grasp_geometry import SHOULDER_B, P, Port, seen, state

from sag_app.control.references import References
from sag_app.mission.context import ArmGeometry, MissionContext
from sag_app.mission.geometry import ARM_FOLD_M, grasp_distance
from sag_app.mission.grasp import (
    WALK_BACK_FOLD_MARGIN_M,
    WALK_STOOD_TOL_M,
    WalkIntoWorkspace,
    grasp_height,
)
from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.params import ObstacleParams

P_OBST = ObstacleParams()


def _leaf(
    front_of_table: float | None,
    object_x: float,
    base_x: float = 0.0,
    obstacles: ObstacleParams = P_OBST,
) -> tuple[WalkIntoWorkspace, MissionContext]:
    """The leaf, the robot at ``base_x`` [m] facing +x, the object ``object_x`` [m] ahead at
    the shoulder's height, a table's mapped edge at ``front_of_table`` [m] (None: no table)
    ahead of the base, in a map of ``obstacles``."""
    geometry = ArmGeometry(SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13))
    ctx = MissionContext(dataclasses.replace(P, obstacles=obstacles), geometry)
    if front_of_table is None:
        ctx.obstacles = ObstacleMap(obstacles)
    else:
        ctx.obstacles = map_with_boxes((1.0 + 1e-9, 1.6, -0.9, 0.9), params=obstacles)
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


def test_too_near_with_something_behind_the_walk_back_ends_while_the_arm_is_unfolded() -> None:
    """The object nearer than the goal, a box's mapped edge just behind the footprint (the room
    sweep: a cylinder behind the robot at a table): the guard stands the walk back, and the
    walk is over while the grasp's wrist point stays outside the folded arm; nearer still, it
    waits."""
    probe, ctx = _leaf(None, 1.0)
    ahead = SHOULDER_B[0] + _goal(probe, ctx)
    back_tol = P.grasp_wr_reach - ARM_FOLD_M - WALK_BACK_FOLD_MARGIN_M
    # the box's front on a cell boundary, the footprint's rear sample 5 mm in front of it
    rear_sample = float(ObstacleMap(P_OBST)._footprint[0].min())
    boundary = P_OBST.cell_m * np.floor(rear_sample / P_OBST.cell_m)
    base_x = boundary + 0.005 - rear_sample
    for nearer, status in ((0.10, Status.SUCCESS), (back_tol + 0.05, Status.RUNNING)):
        leaf, ctx = _leaf(None, ahead - nearer, base_x)
        ctx.obstacles = map_with_boxes((boundary - 0.6, boundary, -0.9, 0.9))
        assert ctx.clear_walk(-0.1, 0.0, count=False) == (0.0, 0.0)
        assert leaf.update() == status
    free, _ = _leaf(None, ahead - 0.10)
    assert free.update() == Status.RUNNING  # nothing behind: it walks back to its goal


def test_a_prepared_wrist_point_out_of_reach_is_accepted_once_the_arm_is_at_rest() -> None:
    """A low object far out (a stance farther out beside a wide table, the room sweep): the
    prepared wrist point lies beyond the arm's reach; once the patience time is over and the
    measured wrist point has rested for REST_S, the leaf is done and the walk-in brings the
    object nearer. An object in reach, its point not reached, keeps it waiting."""
    import dataclasses

    from sag_app.mission.grasp import PREPARE_PATIENCE_S, WristToObjectHeight

    def run(object_x: float, z: float) -> list[Status]:
        geometry = ArmGeometry(
            SHOULDER_B, np.array([11, 12, 13]), np.array([7, 8]), np.arange(6, 13)
        )
        ctx = MissionContext(P, geometry)
        ctx.state = state(0.0, moving=False)
        target = np.array([object_x, 0.0, z])
        ctx.tracker.update(seen(0.0, tuple(target)))
        leaf = WristToObjectHeight("wrist_to_object_height", Port(target))  # type: ignore[arg-type]
        leaf.setup(mission=ctx, refs=References())
        ctx.p_wr_h = np.array([0.70, 0.0, -0.08])  # where the stretched arm stopped
        statuses = []
        for k in range(int((PREPARE_PATIENCE_S + 4.0) / 0.02)):
            ctx.state = dataclasses.replace(ctx.state, t=0.02 * k)
            leaf.tick_once()
            statuses.append(leaf.status)
        return statuses

    far = run(1.35, -0.3)  # the prepared wrist point 0.91 m from the shoulder (base at z 0)
    assert Status.SUCCESS in far
    assert 0.02 * far.index(Status.SUCCESS) > PREPARE_PATIENCE_S
    near = run(1.05, 0.9)  # in reach, not there
    assert Status.SUCCESS not in near


def _stood_for(leaf: WalkIntoWorkspace, ctx: MissionContext, seconds: float) -> list[Status]:
    """The leaf ticked every 20 ms for ``seconds`` of sim time."""
    assert ctx.state is not None
    statuses = []
    for k in range(int(seconds / 0.02)):
        ctx.state = dataclasses.replace(ctx.state, t=0.02 * k)
        statuses.append(leaf.update())
        if statuses[-1] != Status.RUNNING:
            break
    return statuses


def _reach_window(ctx: MissionContext, probe: WalkIntoWorkspace) -> tuple[float, float, float]:
    """The walk's goal [m], and how far beyond it the grasp is last reachable and first out of
    reach [m] (:func:`~sag_app.mission.crouch.reach_from_stand`)."""
    from sag_app.mission.crouch import reach_from_stand

    goal = _goal(probe, ctx)
    z_h = grasp_height(ctx, float(probe.object_h()[2]), float(ctx.base_pose()[0][2]))
    extra = np.arange(WALK_STOOD_TOL_M + 0.01, 0.6, 0.01)
    ok = np.array([reach_from_stand(z_h, goal + e, SHOULDER_B, P, False) for e in extra])
    assert ok[0] and not ok[-1]  # reachable just past the slack, not 0.6 m out
    return goal, float(extra[ok][-1]), float(extra[~ok][0])


def test_stood_farther_out_the_grasp_is_planned_from_where_the_robot_stands() -> None:
    """The guard stands the walk in farther out than the reach's slack (the object deep on a
    wide table): after STOOD_S the grasp is planned from there. Within the arm's reach at some
    dip, the walk is over; beyond it, the leaf fails, logs ``out_of_reach`` and notes the
    stance's side of the object (the heading object -> base, here pi: the robot faces +x).
    (Without the last steps on the body's front: ``dock_front_m`` none.)"""
    from sag_app.mission.events import GraspEvent
    from sag_app.mission.grasp import STOOD_S

    no_dock = dataclasses.replace(P_OBST, dock_front_m=None)
    probe, ctx = _leaf(None, 1.0)
    goal, reach, out = _reach_window(ctx, probe)
    edge = float(ObstacleMap(P_OBST)._footprint[0].max()) + 0.003
    for beyond, status in ((reach - 0.005, Status.SUCCESS), (out + 0.005, Status.FAILURE)):
        leaf, ctx = _leaf(edge, SHOULDER_B[0] + goal + beyond, obstacles=no_dock)
        statuses = _stood_for(leaf, ctx, STOOD_S + 0.5)
        assert statuses[-1] == status
        assert 0.02 * (len(statuses) - 1) >= STOOD_S - 1e-9  # not before it has stood so long
        if status == Status.FAILURE:
            assert ctx.events.last is GraspEvent.OUT_OF_REACH
            [(xy, side)] = ctx.unreachable_stances
            assert abs(abs(side) - np.pi) < 1e-6 and abs(xy[1]) < 1e-9
        else:
            assert ctx.unreachable_stances == [] and ctx.events.last is None


def test_out_of_reach_the_walk_takes_its_last_steps_on_the_body_s_own_front() -> None:
    """Stood out of reach by the footprint's front, the walk goes on with the guard's
    footprint fronted at ``dock_front_m`` (the body's own front): RUNNING after STOOD_S, a
    forward walk commanded, nothing logged or noted. Stood at a table's edge by that footprint
    too, the reach is judged at once after STOOD_S: out of reach, the leaf fails and logs it;
    within reach, the walk is over."""
    from sag_app.mission.events import GraspEvent
    from sag_app.mission.grasp import STOOD_S

    assert P_OBST.dock_front_m is not None and P_OBST.dock_front_m < P_OBST.body_front_m
    probe, ctx = _leaf(None, 1.0)
    goal, reach, out = _reach_window(ctx, probe)
    edge = float(ObstacleMap(P_OBST)._footprint[0].max()) + 0.003
    leaf, ctx = _leaf(edge, SHOULDER_B[0] + goal + out + 0.005)
    statuses = _stood_for(leaf, ctx, STOOD_S + 0.5)
    assert statuses[-1] == Status.RUNNING and len(statuses) == int((STOOD_S + 0.5) / 0.02)
    assert leaf.owner.refs.base.v_forward > 0.0  # walking on, the guard lets it
    assert ctx.events.last is None and ctx.unreachable_stances == []
    dock_edge = float(ObstacleMap(P_OBST)._dock_footprint[0].max()) + 0.003
    assert edge - dock_edge == pytest.approx(P_OBST.body_front_m - P_OBST.dock_front_m, abs=0.03)
    for beyond, status in ((reach - 0.005, Status.SUCCESS), (out + 0.005, Status.FAILURE)):
        leaf, ctx = _leaf(dock_edge, SHOULDER_B[0] + goal + beyond)
        statuses = _stood_for(leaf, ctx, 2 * STOOD_S + 0.5)
        assert statuses[-1] == status
        assert STOOD_S - 1e-9 <= 0.02 * (len(statuses) - 1) < STOOD_S + 0.1  # stood once
        expected = GraspEvent.OUT_OF_REACH if status == Status.FAILURE else None
        assert ctx.events.last is expected
