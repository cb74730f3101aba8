"""Frames rendered in a region of interest alone: their pixels are the whole frame's, and the
vision worker's detections with ``camera.roi_render`` on equal those with it off, field by field,
over a bottle that drifts, jumps and leaves the view (so both the region path and its fallback
to a whole frame run). The coarse probe of a frame with no region of interest: it sees every
blob the whole frame holds, and ``camera.probe_render`` gives the same detections."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Iterator  # noqa: E402

import cv2  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sag_app.app import initial_data  # noqa: E402
from sag_app.errors import ConfigError  # noqa: E402
from sag_app.robot import names  # noqa: E402
from sag_app.robot.model import load_robot  # noqa: E402
from sag_app.scenario import load_scenario  # noqa: E402
from sag_app.sim.world import build_world  # noqa: E402
from sag_app.vision.camera_model import Intrinsics, RgbdFrame  # noqa: E402
from sag_app.vision.detector import ColourDetector, Detection, DetectorConfig  # noqa: E402
from sag_app.vision.renderer import EyeInHandRenderer  # noqa: E402
from sag_app.vision.rgbd_noise import RgbdNoise  # noqa: E402
from sag_app.vision.rgbd_noise_params import CameraNoiseParams, RgbNoiseParams  # noqa: E402
from sag_app.vision.worker import FrameResult, VisionCore, VisionSetup, WorldSnapshot  # noqa: E402

W, H = 320, 240
_NOISE = CameraNoiseParams(seed=5)


@pytest.fixture(scope="module")
def world() -> tuple[mujoco.MjModel, mujoco.MjData]:
    scenario = load_scenario("sag_bottle")
    model = build_world(scenario.world, scenario.sim.timestep_s)
    data = initial_data(model, load_robot(model), scenario)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    return model, data


@pytest.fixture(scope="module")
def renderer(world: tuple[mujoco.MjModel, mujoco.MjData]) -> Iterator[EyeInHandRenderer]:
    with EyeInHandRenderer(world[0], names.CAMERA, W, H) as r:
        yield r


def _bottle_qpos(model: mujoco.MjModel) -> int:
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "bottle")
    return int(model.jnt_qposadr[model.body_jntadr[body]])


def _in_view(data: mujoco.MjData, ahead: float, right: float, down: float) -> np.ndarray:
    """A point ``ahead`` m along the camera's optical axis, moved right and down [m]."""
    cam = mujoco.mj_name2id(data.model, mujoco.mjtObj.mjOBJ_CAMERA, names.CAMERA)
    R = data.cam_xmat[cam].reshape(3, 3)  # MuJoCo camera: x right, y up, -z forward
    return data.cam_xpos[cam] + R @ np.array([right, -down, -ahead])


def _with_bottle(model: mujoco.MjModel, data: mujoco.MjData, p: np.ndarray) -> mujoco.MjData:
    d = mujoco.MjData(model)
    d.qpos[:] = data.qpos
    d.qpos[_bottle_qpos(model) : _bottle_qpos(model) + 3] = p
    mujoco.mj_kinematics(model, d)
    mujoco.mj_camlight(model, d)
    return d


def test_a_region_holds_the_whole_frames_pixels(
    world: tuple[mujoco.MjModel, mujoco.MjData], renderer: EyeInHandRenderer
) -> None:
    model, data = world
    d = _with_bottle(model, data, _in_view(data, 0.8, 0.05, 0.0))
    whole = renderer.render(d)
    assert whole.region is None
    rng = np.random.default_rng(5)
    for _ in range(6):
        u0, u1 = sorted(rng.integers(0, W, 2).tolist())
        v0, v1 = sorted(rng.integers(0, H, 2).tolist())
        part = renderer.render(d, (u0, v0, u1, v1))
        assert part.region == (u0, v0, u1, v1)
        inside = np.zeros((H, W), bool)
        inside[v0 : v1 + 1, u0 : u1 + 1] = True
        np.testing.assert_array_equal(part.rgb[inside], whole.rgb[inside])
        np.testing.assert_array_equal(part.depth[inside], whole.depth[inside])
        assert not part.rgb[~inside].any() and not part.depth[~inside].any()
        np.testing.assert_array_equal(part.p_wc, whole.p_wc)
    # the stencil does not outlive a region render: the next whole frame is the same again
    again = renderer.render(d)
    np.testing.assert_array_equal(again.rgb, whole.rgb)
    np.testing.assert_array_equal(again.depth, whole.depth)
    for bad in ((0, 0, W, 10), (5, 5, 4, 10), (-1, 0, 10, 10)):
        with pytest.raises(ConfigError, match="render region"):
            renderer.render(d, bad)


def test_region_frames_are_only_searched_where_they_were_rendered(
    world: tuple[mujoco.MjModel, mujoco.MjData], renderer: EyeInHandRenderer
) -> None:
    model, data = world
    d = _with_bottle(model, data, _in_view(data, 0.8, 0.0, 0.0))
    detector = ColourDetector(renderer.intrinsics)
    box = detector.detect(renderer.render(d)).bbox
    assert box is not None
    part = renderer.render(d, detector.roi_region(box))
    with pytest.raises(ConfigError, match="whole frame"):
        detector.detect(part)
    u0, v0, u1, v1 = detector.roi_region(box)
    with pytest.raises(ConfigError, match="misses the ROI"):
        detector.detect_in_roi(renderer.render(d, (u0 + 1, v0, u1, v1)), box)


def _paired_frames(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    setups: tuple[VisionSetup, VisionSetup],
    bottle_at: list[np.ndarray],
) -> Iterator[tuple[FrameResult, FrameResult]]:
    """Each bottle position's frame processed by two vision cores, their detections equal."""
    cores = [VisionCore(model, s) for s in setups]
    try:
        for k, p in enumerate(bottle_at):
            d = _with_bottle(model, data, p)
            snap = WorldSnapshot(
                k, 0.01 * k, d.qpos.copy(), d.mocap_pos.copy(), d.mocap_quat.copy(), False
            )
            first, second = (core.process(snap) for core in cores)
            _same(first.detection, second.detection)
            yield first, second
    finally:
        for core in cores:
            core.close()


def _same(a: Detection, b: Detection) -> None:
    assert (a.status, a.bbox, a.area_px, a.touches_border, a.image_px) == (
        b.status, b.bbox, b.area_px, b.touches_border, b.image_px,
    )  # fmt: skip
    for field in ("u", "v", "x", "y", "depth"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    for field in ("p_c", "p_w", "p_b"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


def test_roi_render_gives_the_whole_frame_detections(
    world: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    model, data = world
    path = [(0.0, 0.0)]
    rng = np.random.default_rng(11)
    for k in range(1, 36):
        right, down = path[-1]
        if k == 12:  # a jump: the bottle leaves its region, the whole frame finds it
            right, down = -right - 0.15, 0.08
        elif k in (22, 23):  # out of view, then back
            right, down = 3.0, 0.0
        elif k == 24:
            right, down = 0.1, -0.05
        else:  # a drift the region follows
            right, down = right + rng.uniform(-0.02, 0.02), down + rng.uniform(-0.015, 0.015)
        path.append((right, down))
    setups = (VisionSetup(W, H, roi_render=True), VisionSetup(W, H, roi_render=False))
    bottle_at = [_in_view(data, 0.9, right, down) for right, down in path]
    region_frames = fallbacks = seen = 0
    for with_roi, whole in _paired_frames(model, data, setups, bottle_at):
        assert not whole.roi_only
        region_frames += with_roi.roi_only
        fallbacks += seen and not with_roi.roi_only
        seen = with_roi.detection.visible
    assert region_frames >= 25, region_frames  # the region path ran...
    assert fallbacks >= 2, fallbacks  # ...and so did its fallback (the jump, leaving the view)


def _reference_detection(
    det: ColourDetector, rgb: np.ndarray, depth: np.ndarray
) -> tuple[tuple[int, int, int, int] | None, int, float, np.ndarray | None, bool]:
    """The pipeline written plainly: the whole image labelled, the median over the whole mask;
    and whether two blobs tie for the largest."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    raw = cv2.inRange(hsv, det._low, det._high)
    raw = cv2.morphologyEx(raw, cv2.MORPH_OPEN, det._kernel)
    raw = cv2.morphologyEx(raw, cv2.MORPH_CLOSE, det._kernel)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(raw, connectivity=8)
    if n <= 1:
        return None, 0, float("nan"), None, False
    areas = stats[1:, cv2.CC_STAT_AREA]
    best = 1 + int(np.argmax(areas))
    left, top, bw, bh, area = (int(s) for s in stats[best])
    mask = np.where(labels == best, np.uint8(255), np.uint8(0))
    d = depth[mask > 0]
    d = d[(d > 0.0) & (d < det.config.max_depth_m)]
    z = float(np.median(d)) if d.size else float("nan")
    return (left, top, left + bw - 1, top + bh - 1), area, z, mask, (areas == area).sum() > 1


def test_labelling_the_masks_bounding_box_gives_the_whole_images_blob() -> None:
    """Random blue rectangles (some of equal area: the tie goes to the same blob), at odd and
    even offsets and on the border, over grey: the detector equals the plain pipeline."""
    w, h = 96, 72
    K = Intrinsics.from_fovy(60.0, w, h)
    det = ColourDetector(K, DetectorConfig(target_size_m=None))  # the largest blob, by area
    rng = np.random.default_rng(2)
    ties = found = 0
    for _ in range(300):
        rgb = np.full((h, w, 3), 120, np.uint8)
        # a random plane with millimetre noise: no blob's depths leave a gap (one object each)
        slope = rng.uniform(-0.01, 0.01, 2)  # [m/px]
        plane = rng.uniform(1.0, 2.5) + slope[0] * np.arange(w) + slope[1] * np.arange(h)[:, None]
        depth = (plane + rng.uniform(-0.002, 0.002, (h, w))).astype(np.float32)
        sizes = []
        for _ in range(int(rng.integers(0, 4))):
            bw, bh = (int(x) for x in rng.integers(3, 20, 2))
            if sizes and rng.random() < 0.4:
                bw, bh = sizes[0]  # the same area as the first: a tie for the largest
            sizes.append((bw, bh))
            u, v = int(rng.integers(-4, w - 2)), int(rng.integers(-4, h - 2))
            rgb[max(v, 0) : v + bh, max(u, 0) : u + bw] = (10, 40, 230)
        if rng.random() < 0.3:  # speckle: single blue pixels the opening removes
            ys, xs = rng.integers(0, h, 5), rng.integers(0, w, 5)
            rgb[ys, xs] = (10, 40, 230)
        frame = RgbdFrame(0.0, rgb, depth, K, np.zeros(3), np.eye(3))
        got = det.detect(frame)
        bbox, area, z, mask, tie = _reference_detection(det, rgb, depth)
        assert got.bbox == bbox and got.area_px == area
        if mask is None:
            continue
        found += 1
        ties += tie
        assert got.mask is not None
        np.testing.assert_array_equal(got.mask, mask)
        if area >= det.config.min_area_px:
            np.testing.assert_array_equal(got.depth, z)
    assert found > 150 and ties > 20, (found, ties)


def test_depth_points_come_back_in_the_base_frame_on_their_frames(
    world: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    """Every ``points_every``-th frame returns its thinned depth in the base frame: put in the
    world through the true base pose, the floor points lie on z = 0 and the rest on the stool
    or the bottle (none below the floor); the detections are those of a core without points."""
    model, data = world
    trunk = model.body(names.TRUNK_BODY).id
    d = _with_bottle(model, data, _in_view(data, 0.9, 0.0, 0.0))
    cores = [VisionCore(model, VisionSetup(W, H, points_every=k)) for k in (2, 0)]
    try:
        for k in range(4):
            snap = WorldSnapshot(
                k, 0.01 * k, d.qpos.copy(), d.mocap_pos.copy(), d.mocap_quat.copy(), False
            )
            sampled, plain = (core.process(snap) for core in cores)
            _same(sampled.detection, plain.detection)
            assert plain.points_b is None
            if k % 2:
                assert sampled.points_b is None
                continue
            assert sampled.points_b is not None and len(sampled.points_b) > 100
            R_wb, p_wb = d.xmat[trunk].reshape(3, 3), d.xpos[trunk]
            z = (sampled.points_b.astype(np.float64) @ R_wb.T + p_wb)[:, 2]
            assert z.min() > -0.01
            assert np.count_nonzero(np.abs(z) < 0.01) > 0.2 * len(z)  # the floor
    finally:
        for core in cores:
            core.close()


def test_a_coarse_probe_sees_every_blob_the_whole_frame_holds(
    world: tuple[mujoco.MjModel, mujoco.MjData], renderer: EyeInHandRenderer
) -> None:
    """The bottle near and far, at the image's edges, mostly out of view, and gone: whenever
    the whole frame (noise-free and noisy, at the nominal and at half the exposure) holds a
    blob, even one too small to be the target, the half-resolution probe says it may; with the
    bottle out of view it says not."""
    model, data = world
    detector = ColourDetector(renderer.intrinsics)
    fov = renderer.intrinsics
    noises = [None] + [
        RgbdNoise(CameraNoiseParams(seed=3, rgb=RgbNoiseParams(exposure=e)), W, H)
        for e in (1.0, 0.5)
    ]
    rng = np.random.default_rng(7)
    blobs = nothing = 0
    for k in range(64):
        ahead = float(rng.uniform(0.5, 5.0))
        half_w = ahead * (fov.width / 2) / fov.fx
        half_h = ahead * (fov.height / 2) / fov.fy
        right = float(rng.uniform(-1.15, 1.15)) * half_w  # some only partly in view
        down = float(rng.uniform(-1.15, 1.15)) * half_h
        if k % 8 == 0:
            right = 4.0 * half_w + 1.0  # out of view
        d = _with_bottle(model, data, _in_view(data, ahead, right, down))
        whole = renderer.render(d)
        coarse = renderer.render_coarse(d, 2)
        assert coarse.shape == (H // 2, W // 2, 3)
        for j, noise in enumerate(noises):
            frame = whole if noise is None else noise.frame(whole, k)
            probe = coarse if noise is None else noise.mean_rgb(coarse)
            det = detector.detect(frame)
            may = detector.may_show_target(probe)
            if det.bbox is not None:
                blobs += 1
                assert may, (k, j, ahead, right, down, det.status, det.area_px)
            elif k % 8 == 0:
                nothing += 1
                assert not may, (k, j)
    assert blobs > 60 and nothing >= 20, (blobs, nothing)


def test_probe_render_gives_the_whole_frame_detections(
    world: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    """A bottle that comes into view, is tracked, leaves and comes back: the vision worker's
    detections with ``probe_render`` on equal those with it off, and the probe alone settles the
    frames without the bottle."""
    model, data = world
    path = [3.0] * 6 + [0.3, 0.2, 0.1, 0.0, 0.05] + [3.0] * 5 + [-0.25, -0.2] + [3.0] * 3
    setups = (
        VisionSetup(W, H, probe_render=True, noise=_NOISE),
        VisionSetup(W, H, probe_render=False, noise=_NOISE),
    )
    bottle_at = [_in_view(data, 1.2, right, 0.0) for right in path]
    probed = seen = 0
    for with_probe, whole in _paired_frames(model, data, setups, bottle_at):
        assert not whole.probe_only
        probed += with_probe.probe_only
        seen += with_probe.detection.visible
    assert probed == path.count(3.0) and seen == len(path) - probed, (probed, seen)


def test_a_plain_floor_gives_the_textured_floors_detections_and_points(
    world: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    """``camera.textured_floor`` off draws the floor's checker in its mean colour: the images
    differ on the floor, and the detections (a bottle over the floor, in view and out) and the
    depth points are the textured floor's, bit for bit."""
    model, data = world
    path = [3.0, 0.3, 0.2, 0.1, 0.0, -0.1, -0.2, 3.0, 0.25]
    setups = (
        VisionSetup(W, H, noise=_NOISE, points_every=1, textured_floor=True),
        VisionSetup(W, H, noise=_NOISE, points_every=1, textured_floor=False),
    )
    bottle_at = [_in_view(data, 1.0, right, 0.1) for right in path]
    seen = 0
    for textured, plain in _paired_frames(model, data, setups, bottle_at):
        assert textured.points_b is not None and plain.points_b is not None
        np.testing.assert_array_equal(textured.points_b, plain.points_b)
        seen += plain.detection.visible
    assert seen == len(path) - path.count(3.0), seen
    cores = [EyeInHandRenderer(model, names.CAMERA, W, H, textured_planes=t) for t in (True, False)]
    try:
        textured, plain = (r.render(data) for r in cores)
    finally:
        for r in cores:
            r.close()
    np.testing.assert_array_equal(textured.depth, plain.depth)
    floor = textured.depth < 5.0
    assert np.abs(textured.rgb.astype(int) - plain.rgb.astype(int))[floor].max() > 10
