"""Camera model, renderer and colour detector, on frames rendered from a tiny MJCF scene."""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from sag_app.errors import ConfigError, ModelError  # noqa: E402
from sag_app.robot import names  # noqa: E402
from sag_app.vision.camera_model import (  # noqa: E402
    R_MJCAM_OPT,
    Intrinsics,
    RgbdFrame,
    optical_pose_from_mujoco,
)
from sag_app.vision.detector import (  # noqa: E402
    ColourDetector,
    DetectionStatus,
    DetectorConfig,
)
from sag_app.vision.renderer import EyeInHandRenderer  # noqa: E402

FloatArray = NDArray[np.float64]
log = logging.getLogger(__name__)

MODELS = Path(__file__).resolve().parents[1] / "models"
W, H, FOVY = 640, 480, 42.5
RADIUS, HALF_HEIGHT = 0.035, 0.1175  # the bottle: Ø 7 cm x 23.5 cm

SCENE = f"""
<mujoco>
  <statistic extent="2" center="0 0 0.5"/>
  <visual>
    <global offwidth="{W}" offheight="{H}"/>
    <map znear="0.005" zfar="50"/>
  </visual>
  <worldbody>
    <light pos="0.5 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="30 30 0.1" rgba="0.6 0.6 0.6 1"/>
    <body name="bottle" mocap="true" pos="{1.0 + RADIUS} 0 {HALF_HEIGHT}">
      <geom type="cylinder" size="{RADIUS} {HALF_HEIGHT}" rgba="0.05 0.15 0.9 1"/>
    </body>
    <body name="box" mocap="true" pos="0 5 0.3">
      <geom type="box" size="0.05 0.2 0.3" rgba="0.8 0.3 0.1 1"/>
    </body>
    <body name="rig" mocap="true" pos="0 0 {HALF_HEIGHT}">
      <camera name="eye" xyaxes="0 -1 0 0 0 1" fovy="{FOVY}"/>
    </body>
  </worldbody>
</mujoco>
"""
BOTTLE, BOX, RIG = 0, 1, 2  # mocap indices, in body order


class Scene:
    """The test scene, its renderer and a detector; place things, then render and detect."""

    def __init__(self) -> None:
        self.model = mujoco.MjModel.from_xml_string(SCENE)
        self.data = mujoco.MjData(self.model)
        self.renderer = EyeInHandRenderer(self.model, "eye", W, H)
        self.detector = ColourDetector(self.renderer.intrinsics)
        self.home = self.data.mocap_pos.copy()
        self.home_quat = self.data.mocap_quat.copy()

    def place(
        self,
        bottle: FloatArray | None = None,
        box: FloatArray | None = None,
        camera: tuple[FloatArray, FloatArray] | None = None,
    ) -> None:
        """Move the mocap bodies (``camera`` = rig position and wxyz quaternion); the rest home."""
        self.data.mocap_pos[:] = self.home
        self.data.mocap_quat[:] = self.home_quat
        if camera is not None:
            self.data.mocap_pos[RIG], self.data.mocap_quat[RIG] = camera
        if bottle is not None:
            self.data.mocap_pos[BOTTLE] = bottle
        if box is not None:
            self.data.mocap_pos[BOX] = box
        mujoco.mj_forward(self.model, self.data)

    def frame(self) -> RgbdFrame:
        return self.renderer.render(self.data)


@pytest.fixture(scope="module")
def scene() -> Iterator[Scene]:
    s = Scene()
    yield s
    s.renderer.close()


def visible_surface_centre(axis_centre: FloatArray, cam: FloatArray) -> FloatArray:
    """Point of the bottle's side facing the camera, at the axis-centre height [m]."""
    d = cam - axis_centre
    d[2] = 0.0
    return axis_centre + RADIUS * d / np.linalg.norm(d)


# --------------------------------------------------------------------------- camera model


def test_intrinsics_from_fovy_and_round_trips() -> None:
    K = Intrinsics.from_fovy(FOVY, W, H)
    assert K.fy == pytest.approx(240.0 / np.tan(np.radians(FOVY / 2)))
    assert K.fx == K.fy and (K.cx, K.cy) == (319.5, 239.5)
    p_c = np.array([0.3, -0.2, 1.7])
    u, v = K.project(p_c)
    np.testing.assert_allclose(K.back_project(u, v, 1.7), p_c, atol=1e-12)
    assert K.normalised_to_pixel(*K.pixel_to_normalised(12.0, 400.0)) == pytest.approx((12, 400))
    with pytest.raises(ConfigError):
        Intrinsics.from_fovy(0.0, W, H)


def test_optical_frame_of_a_forward_looking_camera(scene: Scene) -> None:
    scene.place()
    frame = scene.frame()
    # MuJoCo camera: x = -y_w, y = z_w, looks along -z = +x_w. Optical: z fwd, x right, y down.
    np.testing.assert_allclose(frame.R_wc, [[0, 0, 1], [-1, 0, 0], [0, -1, 0]], atol=1e-12)
    np.testing.assert_allclose(frame.p_wc, [0, 0, HALF_HEIGHT], atol=1e-12)
    p, R = optical_pose_from_mujoco(np.zeros(3), np.eye(3).ravel())
    np.testing.assert_array_equal(R, R_MJCAM_OPT)
    assert frame.rgb.shape == (H, W, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (H, W) and frame.depth.dtype == np.float32
    assert not frame.rgb.flags.writeable


def test_unknown_camera_lists_the_cameras(scene: Scene) -> None:
    with pytest.raises(ModelError, match="eye"):
        EyeInHandRenderer(scene.model, "nope", W, H)
    with pytest.raises(ConfigError, match="off-screen"):
        EyeInHandRenderer(scene.model, "eye", 2 * W, H)


def test_rendered_depth_is_metric_z_depth(scene: Scene) -> None:
    """Centre pixel sees the bottle's front at 1.0 m; the floor row obeys z = h / tan(angle)."""
    scene.place()
    frame = scene.frame()
    assert float(frame.depth[H // 2, W // 2]) == pytest.approx(1.0, abs=2e-3)
    K = frame.intrinsics
    v = H - 1  # bottom row: the ray hits the floor at z-depth h / y (y normalised, down)
    _, y = K.pixel_to_normalised(W / 2, v)
    assert float(frame.depth[v, 60]) == pytest.approx(HALF_HEIGHT / y, rel=5e-3)


# ------------------------------------------------------------------------------ detection


@pytest.mark.parametrize(
    "axis_centre",
    [(1.0 + RADIUS, 0.0, HALF_HEIGHT), (1.0, 0.25, HALF_HEIGHT), (1.2, -0.3, 0.2)],
)
def test_3d_estimate_within_2cm_at_1m(scene: Scene, axis_centre: tuple) -> None:
    c = np.array(axis_centre)
    scene.place(bottle=c)
    frame = scene.frame()
    det = scene.detector.detect(frame)
    assert det.visible and det.status is DetectionStatus.OK
    surface = visible_surface_centre(c, frame.p_wc)
    err_surface = float(np.linalg.norm(det.p_w - surface))
    to_axis = ColourDetector(frame.intrinsics, axis_offset_m=np.sqrt(0.75) * RADIUS)
    compensated = to_axis.detect(frame)
    err_axis = float(np.linalg.norm(compensated.p_w - c))
    # bbox centre vs the projection of the true axis centre, in normalised coordinates
    P_c = frame.R_wc.T @ (c - frame.p_wc)
    err_xy = float(np.hypot(det.x - P_c[0] / P_c[2], det.y - P_c[1] / P_c[2]))
    log.info(
        "bottle at %s: |p - surface| %.4f m, |p_comp - axis| %.4f m, |xy - proj(axis)| %.5f, "
        "median depth %.4f m",
        axis_centre,
        err_surface,
        err_axis,
        err_xy,
        det.depth,
    )
    assert err_surface < 0.02
    assert err_axis < 0.02
    assert err_xy < 0.005  # ~3 px at f = 617 px


@pytest.mark.parametrize("pitch_deg", [0.0, 20.0, 40.0])
def test_3d_estimate_from_above_within_2cm(scene: Scene, pitch_deg: float) -> None:
    """Camera 1 m from the axis looking down at it (the robot's camera is pitched 40 deg down at
    home): the visible top cap pulls the bbox centre up, the error grows but stays < 2 cm."""
    pitch = np.radians(pitch_deg)
    c = np.array([1.0 + RADIUS, 0.0, HALF_HEIGHT])
    cam = c - np.array([np.cos(pitch), 0.0, -np.sin(pitch)])
    quat = np.array([np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0])  # about world y: down
    scene.place(bottle=c, camera=(cam, quat))
    frame = scene.frame()
    np.testing.assert_allclose(frame.R_wc[:, 2], (c - cam), atol=1e-9)  # looks at the axis
    det = ColourDetector(frame.intrinsics, axis_offset_m=np.sqrt(0.75) * RADIUS).detect(frame)
    err = float(np.linalg.norm(det.p_w - c))
    log.info("pitch %.0f deg: |p_comp - axis| %.4f m (%s)", pitch_deg, err, det.p_w - c)
    assert det.visible
    assert err < 0.02


def test_centred_bottle_bbox_is_centred_and_depth_is_the_front(scene: Scene) -> None:
    """Symmetric scene: the bbox centre is the principal point (pixel-centre convention)."""
    scene.place()
    det = scene.detector.detect(scene.frame())
    assert det.u == pytest.approx(319.5, abs=0.6)
    assert det.v == pytest.approx(239.5, abs=0.6)
    # median over the silhouette of r sqrt(1 - u^2): 1 + r (1 - sqrt(3) / 2) for the axis at 1 + r
    assert det.depth == pytest.approx(1.0 + RADIUS * (1.0 - np.sqrt(0.75)), abs=2e-3)
    f = scene.renderer.intrinsics.fy
    assert det.area_px == pytest.approx(2 * RADIUS * 2 * HALF_HEIGHT * f * f, rel=0.1)


def test_base_frame_position(scene: Scene) -> None:
    scene.place(bottle=np.array([1.0, 0.2, HALF_HEIGHT]))
    frame = scene.frame()
    yaw = 0.3
    R_wb = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    p_wb = np.array([-0.5, 0.1, 0.6])
    det = scene.detector.detect(frame, R_wb=R_wb, p_wb=p_wb)
    assert det.p_b is not None
    np.testing.assert_allclose(p_wb + R_wb @ det.p_b, det.p_w, atol=1e-12)
    np.testing.assert_allclose(frame.p_wc + frame.R_wc @ det.p_c, det.p_w, atol=1e-12)


@pytest.mark.parametrize(
    ("bottle", "box", "config", "status"),
    [
        ((0.5, 2.0, HALF_HEIGHT), None, None, DetectionStatus.NO_BLOB),  # out of view
        ((-1.0, 0.0, HALF_HEIGHT), None, None, DetectionStatus.NO_BLOB),  # behind the camera
        (None, (0.6, 0.0, 0.3), None, DetectionStatus.NO_BLOB),  # hidden behind a box
        ((5.0, 0.0, HALF_HEIGHT), None, DetectorConfig(min_area_px=400), DetectionStatus.TOO_SMALL),
        ((0.12, 0.0, HALF_HEIGHT), None, None, DetectionStatus.TOO_CLOSE),
        (
            (1.0, 0.5, HALF_HEIGHT),
            None,
            DetectorConfig(reject_border=True),
            DetectionStatus.TOUCHES_BORDER,
        ),
    ],
)
def test_not_visible_is_a_status(
    scene: Scene,
    bottle: tuple | None,
    box: tuple | None,
    config: DetectorConfig | None,
    status: DetectionStatus,
) -> None:
    scene.place(
        bottle=None if bottle is None else np.array(bottle),
        box=None if box is None else np.array(box),
    )
    frame = scene.frame()
    det = ColourDetector(frame.intrinsics, config).detect(frame)
    assert det.status is status
    assert not det.visible
    assert np.isnan(det.x) and np.all(np.isnan(det.p_w))


def test_far_small_and_clipped_bottles_are_still_seen(scene: Scene) -> None:
    """The counterparts of the rejections above, with the default configuration."""
    for bottle in ((5.0, 0.0, HALF_HEIGHT), (1.0, 0.5, HALF_HEIGHT)):
        scene.place(bottle=np.array(bottle))
        det = scene.detector.detect(scene.frame())
        assert det.visible, bottle
    assert det.touches_border


def test_no_depth_on_a_synthetic_frame() -> None:
    K = Intrinsics.from_fovy(FOVY, 64, 48)
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[10:30, 20:40] = (10, 40, 230)
    depth = np.full((48, 64), 50.0, np.float32)  # far plane everywhere: no return
    frame = RgbdFrame(0.0, rgb, depth, K, np.zeros(3), np.eye(3))
    det = ColourDetector(K, DetectorConfig(min_area_px=10)).detect(frame)
    assert det.status is DetectionStatus.NO_DEPTH
    assert det.bbox == (20, 10, 39, 29) and det.area_px == 400
    assert det.mask is not None and int(det.mask.sum()) == 400 * 255


def test_detector_config_is_validated() -> None:
    with pytest.raises(ConfigError):
        DetectorConfig(hsv_low=(130, 0, 0), hsv_high=(100, 255, 255))
    with pytest.raises(ConfigError):
        DetectorConfig(kernel_px=4)
    with pytest.raises(ConfigError):
        DetectorConfig(min_depth_m=2.0, max_depth_m=1.0)


def test_renderer_matches_mujoco_renderer_and_restores_the_model(scene: Scene) -> None:
    """Single-pass colour + depth equals mujoco.Renderer's two passes (no multisampling)."""
    scene.place(bottle=np.array([1.0, 0.2, 0.15]))
    frame = scene.frame()
    assert scene.model.vis.quality.offsamples == 4  # MuJoCo's default, untouched
    scene.model.vis.quality.offsamples = 0
    ref = mujoco.Renderer(scene.model, H, W)
    scene.model.vis.quality.offsamples = 4
    try:
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            ref.scene.flags[flag] = False
        ref.update_scene(scene.data, camera="eye")
        rgb = ref.render()
        ref.enable_depth_rendering()
        depth = ref.render()
    finally:
        ref.close()
    np.testing.assert_array_equal(frame.rgb, rgb)
    np.testing.assert_allclose(frame.depth, depth, atol=1e-6)


def test_robot_camera_contract() -> None:
    """models/scene.xml: the eye-in-hand camera, its site, fovy and an upright image at home."""
    model = mujoco.MjModel.from_xml_path(str(MODELS / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    with EyeInHandRenderer(model, names.CAMERA, W, H) as renderer:
        frame = renderer.render(data)
    assert renderer.intrinsics.fy == pytest.approx(Intrinsics.from_fovy(FOVY, W, H).fy, rel=0.02)
    site = model.site(names.SITE_CAMERA).id
    np.testing.assert_allclose(data.site_xpos[site], frame.p_wc, atol=1e-9)
    np.testing.assert_allclose(
        data.site_xmat[site].reshape(3, 3) @ R_MJCAM_OPT, frame.R_wc, atol=1e-9
    )
    # upright: the optical y axis (image down) points down in the world; the floor is nearer
    # at the bottom of the image than at the top
    assert frame.R_wc[2, 1] < 0.0
    assert np.median(frame.depth[-20:]) < np.median(frame.depth[H // 2 : H // 2 + 20])


@pytest.mark.parametrize("position", [(1.2, -0.1, 0.0), (0.9, 0.2, 0.05)])
def test_prop_bottle_with_neck_within_2cm(position: tuple) -> None:
    """models/props/bottle.xml (body + narrower neck) vs its ``bottle_centre`` site."""
    spec = mujoco.MjSpec.from_string(SCENE)
    prop = mujoco.MjSpec.from_file(str(MODELS / "props" / "bottle.xml"))
    spec.worldbody.add_frame(pos=list(position)).attach_body(prop.body("bottle"), "prop_", "")
    model = spec.compile()
    data = mujoco.MjData(model)
    data.mocap_pos[BOTTLE] = (-3.0, 0.0, 0.0)  # the test cylinder: behind the camera
    mujoco.mj_forward(model, data)
    with EyeInHandRenderer(model, "eye", W, H) as renderer:
        frame = renderer.render(data)
    centre = data.site_xpos[model.site("prop_bottle_centre").id]
    det = ColourDetector(frame.intrinsics, axis_offset_m=np.sqrt(0.75) * RADIUS).detect(frame)
    err = float(np.linalg.norm(det.p_w - centre))
    log.info("prop bottle at %s: |p_comp - centre| %.4f m", position, err)
    assert det.visible
    assert err < 0.02


def test_among_blobs_of_its_colour_the_target_is_the_one_of_its_size() -> None:
    """A bottle-sized blob (0.07 x 0.235 m) and a larger box-sized one (0.3 x 0.3 m) of the
    same blue at the same depth: the size cue picks the bottle, wherever the box is; by area
    alone (``target_size_m = None``) the box would be taken. One blob is taken as it is."""
    w, h = 320, 240
    K = Intrinsics.from_fovy(60.0, w, h)
    z = 1.5

    def box(rgb: np.ndarray, u: int, v: int, width_m: float, height_m: float) -> tuple[int, ...]:
        bw, bh = round(width_m * K.fx / z), round(height_m * K.fy / z)
        rgb[v : v + bh, u : u + bw] = (10, 40, 230)
        return (u, v, u + bw - 1, v + bh - 1)

    for box_u in (20, 200):
        rgb = np.full((h, w, 3), 120, np.uint8)
        bottle_u = 150 if box_u == 20 else 40
        bottle = box(rgb, bottle_u, 80, 0.07, 0.235)
        decoy = box(rgb, box_u, 60, 0.3, 0.3)
        frame = RgbdFrame(0.0, rgb, np.full((h, w), z, np.float32), K, np.zeros(3), np.eye(3))
        assert ColourDetector(K).detect(frame).bbox == bottle
        by_area = ColourDetector(K, DetectorConfig(target_size_m=None)).detect(frame)
        assert by_area.bbox == decoy
    alone = np.full((h, w, 3), 120, np.uint8)
    only = box(alone, 20, 60, 0.3, 0.3)
    frame = RgbdFrame(0.0, alone, np.full((h, w), z, np.float32), K, np.zeros(3), np.eye(3))
    assert ColourDetector(K).detect(frame).bbox == only


@pytest.mark.parametrize("held_depth", [0.0, 0.06])  # no return, or nearer than min_depth_m
def test_a_blob_in_front_of_the_camera_wins_over_the_size_cue(held_depth: float) -> None:
    """A box held in the hand covers 28 % of the image, too close for the depth camera; a can
    of its colour 0.65 m away is nearer the target's size (the room sweep): the held one is
    the target (one measured nearer than ``min_depth_m`` whatever its size). A small blob
    without depth is not in front of the camera."""
    w, h = 320, 240
    K = Intrinsics.from_fovy(60.0, w, h)
    rgb = np.full((h, w, 3), 120, np.uint8)
    depth = np.full((h, w), 0.65, np.float32)
    rgb[100:240, 0:160] = (10, 40, 230)  # the held box: 29 % of the image
    depth[100:240, 0:160] = held_depth
    can = (240, 60, 240 + round(0.066 * K.fx / 0.65) - 1, 60 + round(0.122 * K.fy / 0.65) - 1)
    rgb[can[1] : can[3] + 1, can[0] : can[2] + 1] = (10, 40, 230)
    frame = RgbdFrame(0.0, rgb, depth, K, np.zeros(3), np.eye(3))
    size = DetectorConfig(target_size_m=(0.0764, 0.15))
    assert ColourDetector(K, size).detect(frame).bbox == (0, 100, 159, 239)
    rgb[100:240, 0:160] = 120
    rgb[200:210, 0:10] = (10, 40, 230)  # 100 px without depth: a hole, far or near
    depth[200:210, 0:10] = 0.0
    frame = RgbdFrame(0.0, rgb, depth, K, np.zeros(3), np.eye(3))
    assert ColourDetector(K, size).detect(frame).bbox == can


@pytest.mark.parametrize("behind_m", [0.12, 0.03])
def test_of_two_objects_of_one_colour_one_behind_the_other_the_front_one_stays(
    behind_m: float,
) -> None:
    """A mug-sized blob of the bottle's colour 12 cm behind the bottle and overlapping it in
    the image (the room sweep): one blob in the colour mask; the part beyond the depths' gap
    leaves it, and the bottle's box is what remains. At 3 cm the depths touch: one blob."""
    from sag_app.vision.detector import depth_gap_m

    w, h = 320, 240
    K = Intrinsics.from_fovy(60.0, w, h)
    z = 0.6
    assert 0.12 > depth_gap_m(z) > 0.03
    rgb = np.full((h, w, 3), 120, np.uint8)
    depth = np.full((h, w), 3.0, np.float32)
    mug_w, mug_h = round(0.105 * K.fx / (z + behind_m)), round(0.095 * K.fy / (z + behind_m))
    mug = (135, 140, 135 + mug_w - 1, 140 + mug_h - 1)  # its left part behind the bottle
    rgb[mug[1] : mug[3] + 1, mug[0] : mug[2] + 1] = (10, 40, 230)
    depth[mug[1] : mug[3] + 1, mug[0] : mug[2] + 1] = z + behind_m
    bw, bh = round(0.07 * K.fx / z), round(0.235 * K.fy / z)
    bottle = (120, 60, 120 + bw - 1, 60 + bh - 1)
    rgb[bottle[1] : bottle[3] + 1, bottle[0] : bottle[2] + 1] = (10, 40, 230)
    depth[bottle[1] : bottle[3] + 1, bottle[0] : bottle[2] + 1] = z
    frame = RgbdFrame(0.0, rgb, depth, K, np.zeros(3), np.eye(3))
    det = ColourDetector(K).detect(frame)
    if behind_m > depth_gap_m(z):
        assert det.bbox == bottle and det.depth == pytest.approx(z)
    else:
        assert det.bbox == (bottle[0], bottle[1], mug[2], max(bottle[3], mug[3]))


def test_a_blob_on_the_robots_own_legs_is_never_the_target() -> None:
    """The camera 0.3 m ahead of the base at its height, looking ahead: a big blob 0.3 m
    away (a leg of the target's hue, inside the body's box) and the bottle 1.5 m away. With
    the base pose the bottle is the target; alone the leg gives no blob; without the base
    pose the detector cannot tell and takes the larger."""
    w, h = 320, 240
    K = Intrinsics.from_fovy(60.0, w, h)
    R_wc = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # optical z = x
    p_wc = np.array([0.3, 0.0, 0.5])
    R_wb, p_wb = np.eye(3), np.array([0.0, 0.0, 0.5])
    rgb = np.full((h, w, 3), 120, np.uint8)
    depth = np.full((h, w), 5.0, np.float32)
    rgb[100:200, 20:120], depth[100:200, 20:120] = (10, 40, 230), 0.3  # the leg, lower left
    bottle = (200, 100, 207, 123)  # 0.07 x 0.235 m at 1.5 m: about 8 x 24 px
    rgb[100:124, 200:208], depth[100:124, 200:208] = (10, 40, 230), 1.5
    frame = RgbdFrame(0.0, rgb, depth, K, p_wc, R_wc)
    seen = ColourDetector(K, DetectorConfig(target_size_m=None)).detect(frame, R_wb, p_wb)
    assert seen.status is DetectionStatus.OK and seen.bbox == bottle
    assert seen.p_b is not None and seen.p_b[0] > 1.5
    blind = ColourDetector(K, DetectorConfig(target_size_m=None)).detect(frame)
    assert blind.bbox == (20, 100, 119, 199)
    leg_only = rgb.copy()
    leg_only[100:124, 200:208] = 120
    frame = RgbdFrame(0.0, leg_only, depth, K, p_wc, R_wc)
    assert ColourDetector(K).detect(frame, R_wb, p_wb).status is DetectionStatus.NO_BLOB
