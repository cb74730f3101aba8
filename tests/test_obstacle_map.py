"""The obstacle map from depth points, and the walk's guard against what it holds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from obstacle_maps import map_with_boxes

from sag_app.mission.obstacle_map import ObstacleMap
from sag_app.mission.params import ObstacleParams
from sag_app.robot.state import RobotState
from sag_app.vision.camera_model import Intrinsics
from sag_app.vision.depth_points import DepthSampler

P_OBST = ObstacleParams()
#: the footprint's front with the margin, ahead of the base origin [m]
FRONT = P_OBST.body_front_m + P_OBST.margin_m


def _state(x: float = 0.0, y: float = 0.0, yaw: float = 0.0, z: float = 0.5) -> RobotState:
    q = np.zeros(7)
    q[:3] = (x, y, z)
    q[3:7] = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    return RobotState(0.0, q, np.zeros(6), np.zeros(0), np.zeros(4, dtype=bool))


def _box_points(centre_w: tuple[float, float], half: float, top: float) -> np.ndarray:
    """Points on a box's faces and top, in the world [m] (N, 3)."""
    s = np.linspace(-half, half, 9)
    z = np.linspace(0.0, top, 9)
    cx, cy = centre_w
    faces = [np.stack([np.full_like(zz, cx + sgn * half), cy + ss, zz], -1)
             for sgn in (-1, 1) for ss, zz in [np.meshgrid(s, z)]]  # fmt: skip
    gx, gy = np.meshgrid(s, s)
    top_face = np.stack([cx + gx, cy + gy, np.full_like(gx, top)], -1)
    return np.concatenate([f.reshape(-1, 3) for f in [*faces, top_face]])


def _floor_points(centre_w: tuple[float, float], half: float) -> np.ndarray:
    g = np.arange(-half, half, 0.02)
    gx, gy = np.meshgrid(centre_w[0] + g, centre_w[1] + g)
    return np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], -1)


def _to_base(points_w: np.ndarray, state: RobotState) -> np.ndarray:
    yaw = 2.0 * math.atan2(state.q[5], state.q[6])
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return ((points_w - state.base_pos) @ R).astype(np.float32)


def test_the_depth_sampler_back_projects_every_kept_pixel() -> None:
    k = Intrinsics.from_fovy(42.0, 64, 48)
    depth = np.full((48, 64), 2.0, dtype=np.float32)
    depth[0:8, :] = 10.0  # beyond range: dropped
    depth[:, 0:8] = 0.0  # holes: dropped
    pts = DepthSampler(k, 4, 0.3, 4.0).points(depth)
    assert pts.shape == ((48 - 8) // 4 * ((64 - 8) // 4), 3)
    assert np.all(pts[:, 2] == 2.0)
    u, v = 8, 8  # the first kept pixel
    assert np.allclose(pts[0], k.back_project(u, v, 2.0), atol=1e-6)


def test_a_box_seen_twice_is_occupied_and_floor_seen_later_clears_it() -> None:
    m = ObstacleMap(ObstacleParams())
    state = _state()
    box = _box_points((2.0, 0.0), 0.15, 0.5)
    for _ in range(2):
        m.insert(_to_base(box, state), state)
    occ = m.occupied_points()
    assert len(occ) > 0
    assert np.all(np.abs(occ[:, 0] - 2.0) < 0.25) and np.all(np.abs(occ[:, 1]) < 0.25)
    for _ in range(8):  # the box is gone: the floor there is seen
        m.insert(_to_base(_floor_points((2.0, 0.0), 0.4), state), state)
    assert len(m.occupied_points()) == 0


def test_the_robots_own_legs_seen_from_the_hand_are_not_obstacles() -> None:
    m = ObstacleMap(ObstacleParams())
    state = _state()
    legs = _box_points((0.4, 0.2), 0.05, 0.4)
    for _ in range(5):
        m.insert(_to_base(legs, state), state)
    assert len(m.occupied_points()) == 0


@pytest.mark.parametrize("yaw", [0.0, 0.7])
def test_the_guard_stops_a_walk_into_an_obstacle_and_lets_it_walk_away(yaw: float) -> None:
    m = ObstacleMap(ObstacleParams())
    state = _state(yaw=yaw)
    ahead = FRONT + 0.18 + 0.15  # the box's near face 0.18 m beyond the margin
    centre = (ahead * math.cos(yaw), ahead * math.sin(yaw))
    for _ in range(3):
        m.insert(_to_base(_box_points(centre, 0.15, 0.5), state), state)
    xy = state.base_pos[:2]
    assert m.clear_walk(xy, yaw, 0.1, 0.0) == (0.1, 0.0)  # slowly: 6 cm in the look-ahead
    slowed = m.clear_walk(xy, yaw, 0.5, 0.0)  # 30 cm would reach it: slowed
    assert slowed == (0.25, 0.0) if yaw == 0.0 else 0.0 < slowed[0] < 0.5
    assert m.clear_walk(xy, yaw, 2.0, 0.0) == (0.0, 0.0)  # even a quarter of it reaches it
    assert m.clear_walk(xy, yaw, -0.5, 0.0) == (-0.5, 0.0)  # backwards is free
    assert m.clear_walk(xy, yaw, 0.0, 0.4) == (0.0, 0.4)  # sideways is free
    # the object on the box is the target: the box is its support, no obstacle
    target = np.array([centre[0], centre[1], 0.6])
    assert m.clear_walk(xy, yaw, 2.0, 0.0, target) == (2.0, 0.0)


def test_a_robot_touching_an_obstacle_may_walk_out_but_not_further_in() -> None:
    m = ObstacleMap(ObstacleParams())
    state = _state()
    for _ in range(3):
        # the box's near face 2 cm inside the footprint's margin
        m.insert(_to_base(_box_points((FRONT - 0.02 + 0.15, 0.0), 0.15, 0.5), state), state)
    xy = state.base_pos[:2]
    assert m.footprint_hits(xy, 0.0) > 0
    assert m.clear_walk(xy, 0.0, 0.3, 0.0) == (0.0, 0.0)
    assert m.clear_walk(xy, 0.0, -0.3, 0.0) == (-0.3, 0.0)


def test_a_box_between_camera_and_object_blocks_the_sight_line_and_not_the_one_beside_it() -> None:
    m = ObstacleMap(ObstacleParams())
    state = _state()
    for _ in range(3):  # a box 0.3 m wide at (1.7, 0), seen from the origin
        m.insert(_to_base(_box_points((1.7, 0.0), 0.15, 1.2), state), state)
    target = np.array([3.0, 0.0, 0.6])
    assert not m.sight_clear(np.array([0.5, -0.1]), target[:2], 0.1, target)
    assert m.sight_clear(np.array([0.5, 0.9]), target[:2], 0.1, target)
    # a line passing 0.145 m beside the box's face: clear when thin, blocked 0.15 m either side
    a = np.array([0.5, 0.15 + 0.12 + 0.025])
    b = np.array([3.0, 0.15 + 0.12 + 0.025])
    assert m.sight_clear(a, b, 0.0) and not m.sight_clear(a, b, 0.15)
    # the object's own support is not in the way
    on_box = np.array([1.7, 0.0, 1.3])
    assert m.sight_clear(np.array([0.5, 0.0]), on_box[:2], 0.1, on_box)


def test_the_stance_test_rejects_the_table_and_accepts_the_floor_before_it() -> None:
    m = map_with_boxes((4.2, 4.7, -0.5, 0.5))
    reach = FRONT  # the footprint's front with the margin
    assert not m.may_stand(np.array([4.45, 0.0]), 0.0)  # on the table
    assert not m.may_stand(np.array([4.2 - reach + 0.06, 0.0]), 0.0)  # its nose over the edge
    assert m.may_stand(np.array([4.2 - reach - 0.06, 0.0]), 0.0)  # just short of it
    # the same place turned 40° sweeps a corner of the footprint over the table
    assert not m.may_stand(np.array([4.2 - reach - 0.06, 0.0]), math.radians(40.0))
    # the target on the table's edge: only its surroundings (within 0.35 m) do not count
    target = np.array([4.25, 0.0, 0.8])
    assert not m.may_stand(np.array([4.2 - reach + 0.06, 0.0]), 0.0, target)
    stool = map_with_boxes((4.2, 4.4, -0.1, 0.1))  # a support all within them
    assert not stool.may_stand(np.array([4.2 - reach + 0.06, 0.0]), 0.0)
    assert stool.may_stand(np.array([4.2 - reach + 0.06, 0.0]), 0.0, target)


def test_the_stance_test_at_many_places_is_the_one_at_each() -> None:
    m = map_with_boxes((4.2, 4.7, -0.5, 0.5))
    rng = np.random.default_rng(3)
    xy = rng.uniform([2.5, -1.5], [5.5, 1.5], size=(200, 2))
    yaw = rng.uniform(-math.pi, math.pi, size=200)
    many = m.may_stand_many(xy, yaw)
    assert 0 < many.sum() < 200
    assert [m.may_stand(p, y) for p, y in zip(xy, yaw, strict=True)] == many.tolist()


def test_a_turn_that_would_sweep_the_body_over_a_post_is_not_clear_until_it_steps_away() -> None:
    m = map_with_boxes((0.65, 0.8, 0.25, 0.4))  # a post behind the robot's right rear leg
    xy, yaw = np.zeros(2), 2.26
    assert m.may_stand(xy, yaw)  # it stands clear of it
    assert not m.clear_turn(xy, yaw, yaw + math.pi - 0.01)  # turning round either way
    assert not m.clear_turn(xy, yaw, yaw - math.pi + 0.01)  # sweeps a leg over it
    assert m.clear_turn(xy, yaw, yaw - 0.5)  # the rear swings away from it
    away = m.away(xy)
    assert away is not None and float(away @ np.array([0.72, 0.31])) < 0.0
    stepped = xy + 0.45 * away
    assert m.clear_turn(stepped, yaw, yaw + math.pi - 0.01)
    assert m.clear_turn(stepped, yaw, yaw - math.pi + 0.01)


def test_the_footprint_holds_the_legs_and_trunk_standing() -> None:
    """The footprint with its margin holds every collision geom of the trunk and the legs of
    the model standing (the trunk's box 0.58 m ahead of the base origin, the rear thighs
    0.73 m behind it) and trotting (the front shanks walked to 0.574 m ahead and the rear ones
    to 0.767 m behind in ``sag_bottle``, measured), with 5 cm to spare. The arm, above the
    trunk, is not in it."""
    import itertools

    import mujoco

    from sag_app.robot.model import load_robot
    from sag_app.scenario import load_scenario
    from sag_app.sim.world import build_world

    robot = load_robot(build_world(load_scenario("sag_bottle").world, 0.001))
    model = robot.mj
    data = mujoco.MjData(model)
    robot.set_standing(data)
    trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
    R, p = data.xmat[trunk].reshape(3, 3), data.xpos[trunk]
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    along, across = [], []
    for g in range(model.ngeom):
        body = model.geom_bodyid[g]
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or ""
        collides = model.geom_contype[g] or model.geom_conaffinity[g]
        if model.body_rootid[body] != model.body_rootid[trunk] or name.startswith(
            ("arm", "grip", "camera")
        ):
            continue  # fmt: skip
        if not collides:
            continue
        c, h = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        pts = data.geom_xpos[g] + (c + corners * h) @ data.geom_xmat[g].reshape(3, 3).T
        rel = (pts - p) @ R
        along += [rel[:, 0].min(), rel[:, 0].max()]
        across.append(np.abs(rel[:, 1]).max())
    assert len(along) >= 2 * 9  # the trunk and eight leg links at least
    margin = P_OBST.margin_m
    assert P_OBST.body_front_m + margin >= max(max(along), 0.574) + 0.05
    assert P_OBST.body_rear_m + margin >= max(-min(along), 0.767) + 0.05
    assert P_OBST.body_half_width_m + margin >= max(max(across), 0.421) + 0.05
