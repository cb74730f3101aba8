"""Colour detection of the blue target in an RGB-D frame (paper Sec. IV: colour segmentation).

Pipeline (on a region of interest first when one is given, see :meth:`ColourDetector.detect`):
RGB → HSV → ``inRange`` → opening + closing → largest connected component → bounding
box → centre pixel → normalised ``(x, y)`` via the intrinsics (the IBVS point feature, eq. 11);
depth ``Z`` = median of the valid depths under the mask; 3D point ``Z [x, y, 1]`` in the optical
frame, then in the world (and the base, if its pose is given).

Which 3D point: the bounding-box centre ray at the *median visible-surface depth*. For a
cylinder seen side-on that is about ``0.87 r`` in front of the axis (the median of
``r sqrt(1 - u^2)`` over the uniformly sampled silhouette width ``u``); pass
``axis_offset_m = (sqrt(3) / 2) r`` to push the point back along the ray onto the axis.
Measured on rendered 640x480 frames at 1 m (``tests/test_detector.py``): 0.4–5 mm seen
side-on; 1.6 cm from 40 deg above, where the visible top cap lifts the bbox centre.

Not seeing the target is a status (:class:`DetectionStatus`), never an exception.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from numpy.typing import NDArray

from sag_app.errors import ConfigError
from sag_app.robot.frames import wrap_quarter, yaw_of
from sag_app.vision.camera_model import Intrinsics, RgbdFrame

FloatArray = NDArray[np.float64]

ROI_GROW = 0.5  # a region of interest is the last box grown by this fraction of its size...
ROI_MIN_PX = 24  # ...and by at least this many pixels, on every side


class DetectionStatus(enum.Enum):
    """Why a detection is (not) usable."""

    OK = "ok"
    NO_BLOB = "no_blob"  # no pixel in the colour range (out of view or occluded)
    TOO_SMALL = "too_small"  # largest blob below min_area_px (far away or mostly hidden)
    TOUCHES_BORDER = "touches_border"  # blob clipped by the image edge (only if rejected)
    NO_DEPTH = "no_depth"  # no valid depth under the mask
    TOO_CLOSE = "too_close"  # median depth below min_depth_m (depth sensor blind zone)


@dataclass(frozen=True, slots=True)
class DetectorConfig:
    """HSV thresholds (OpenCV ranges: H in [0, 180), S, V in [0, 255]) and validity limits.

    Attributes:
        hsv_low: lower HSV bound (inclusive).
        hsv_high: upper HSV bound (inclusive).
        kernel_px: side of the square structuring element for opening/closing [px] (odd, >= 1).
        min_area_px: smallest accepted blob [px].
        min_depth_m: depths below this are "too close" [m] (D435i min-Z ≈ 0.1–0.2 m).
        max_depth_m: depths at or above this are invalid (no return / far plane) [m].
        reject_border: report a blob touching the image border as not visible.
        target_size_m: the target's width and height [m] (a bottle's 0.07 x 0.235 m), or
            None. With two or more blobs of at least ``min_area_px`` in the image (the target
            among things of its colour), the blob whose metric size (its box's pixels times its
            median depth over the focal length) is nearest this, on a log scale, is the
            target, not the largest, unless one is in front of the camera: nearer than
            ``min_depth_m``, or with no valid depth under it and covering at least
            :data:`NEAR_AREA_FRACTION` of the image (too close for the depth camera). That one
            (the largest such) is what the hand holds, whatever else of its colour the camera
            sees. One blob is the target whatever its size.
        body_box_b: the box, in the base frame ``((x0, x1), (y0, y1), (z0, z1))`` [m], where
            the robot's own legs are (the footprint, below the trunk's top), or None. With the
            base pose given, a blob whose point (its box's centre ray at its median depth) lies
            in it is the robot's own body seen from the hand (an orange leg within a yellow
            target's hues), never the target: it is left out before the target is chosen.
            A blob nearer than ``min_depth_m`` is not (the object in the hand).
        faces: measure the yaw of the blob's vertical faces (``Detection.face_yaw_b``,
            ``face_yaw_w``; a box target's): 0.2-0.6 ms a frame, left out for other kinds.
    """

    hsv_low: tuple[int, int, int] = (100, 120, 40)
    hsv_high: tuple[int, int, int] = (135, 255, 255)
    kernel_px: int = 3
    min_area_px: int = 60
    min_depth_m: float = 0.15
    max_depth_m: float = 10.0
    reject_border: bool = False
    target_size_m: tuple[float, float] | None = (0.07, 0.235)
    body_box_b: tuple[tuple[float, float], ...] | None = (
        (-0.65, 0.65),
        (-0.40, 0.40),
        (-0.8, 0.05),
    )
    faces: bool = False

    def __post_init__(self) -> None:
        limits = (180, 256, 256)
        for lo, hi, top in zip(self.hsv_low, self.hsv_high, limits, strict=True):
            if not 0 <= lo <= hi < top:
                raise ConfigError(f"bad HSV range {self.hsv_low}..{self.hsv_high}")
        if self.kernel_px < 1 or self.kernel_px % 2 == 0:
            raise ConfigError(f"kernel_px must be odd and >= 1, got {self.kernel_px}")
        if self.min_area_px < 1:
            raise ConfigError(f"min_area_px must be >= 1, got {self.min_area_px}")
        if not 0.0 <= self.min_depth_m < self.max_depth_m:
            raise ConfigError(
                f"need 0 <= min_depth_m < max_depth_m, got {self.min_depth_m}, {self.max_depth_m}"
            )


#: a coarse probe's colour range is the detector's widened by this much (H, S, V): it must pass
#: every pixel the whole frame's range may pass, through the camera's noise (up to ~25 DN per
#: channel at full brightness) and the shading between a probe's sample and its neighbours
PROBE_WIDEN_HSV = (10, 50, 20)

#: the rows below a blob's bbox, and the columns either side of its centre, whose depth tells
#: whether its lower edge is the object's own (:meth:`ColourDetector._occluded_below`) [px] ...
BELOW_ROWS = (2, 9)
BELOW_HALF_COLS = 3
#: ... it is not when they are this much nearer than the blob [m]
OCCLUDER_NEARER_M = 0.1
#: a blob's lower edge: its mask's lowest rows [px]
LOW_EDGE_ROWS = 3
#: a blob with no valid depth under it covering this much of the image is in front of the
#: camera, too close for the depth (a box held in the hand: 28 % of the image, the room sweep)
NEAR_AREA_FRACTION = 0.05

#: a blob's face yaw (:meth:`ColourDetector._face_yaw`) from at most every this-many-th row
#: and column of its mask [px], so that at least ``FACE_MIN_COLUMNS`` columns cross it ...
FACE_STRIDE_PX = 4
FACE_MIN_COLUMNS = 24
#: ... from no fewer valid points than this ...
FACE_MIN_POINTS = 12
#: ... a row's points bend at a corner where one is this far off the chord between its ends [m]
FACE_CORNER_M = 0.004
#: ... and a face's chord counts from this long [m]
FACE_MIN_CHORD_M = 0.01


#: two objects of one colour are told apart where their depths leave this much empty [m] ...
DEPTH_GAP_M = 0.05
#: ... plus this much per m² of the nearer one's depth (the stereo depth's noise grows with its
#: square: 1.5 cm at 2 m, 3.4 cm at 3 m on the camera's model) [1/m]
DEPTH_GAP_PER_M2 = 0.02
#: the depths' histogram bin for finding such a gap [m]
DEPTH_GAP_BIN_M = 0.01


def depth_gap_m(z: float) -> float:
    """The empty depth range [m] that parts two objects whose nearer one is ``z`` [m] away."""
    return DEPTH_GAP_M + DEPTH_GAP_PER_M2 * z * z


def _depth_cut(d: NDArray[np.float32], near: float, gap: float) -> float | None:
    """The depth [m] at the start of the first run of at least ``gap`` [m] without any of the
    depths ``d`` (whose least is ``near``), or None if there is none."""
    bins = ((d - near) * (1.0 / DEPTH_GAP_BIN_M)).astype(np.intp)
    empty = np.bincount(bins) == 0
    if not empty.any():
        return None
    need = math.ceil(gap / DEPTH_GAP_BIN_M)
    edges = np.diff(np.concatenate(([0], empty.view(np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    wide = np.flatnonzero(ends - starts >= need)
    return None if not wide.size else near + DEPTH_GAP_BIN_M * float(starts[wide[0]])


@dataclass(frozen=True, slots=True, eq=False)
class Detection:
    """Result of one detection. Geometric fields are NaN / zero when unavailable.

    Attributes:
        t: time of the frame [s].
        status: OK or why not.
        bbox: ``(u_min, v_min, u_max, v_max)`` inclusive pixel bounds, or ``None``.
        area_px: blob area [px] (0 if no blob).
        touches_border: the blob reaches the image edge (its bbox centre is then biased).
        u, v: bbox centre [px].
        x, y: bbox centre in normalised image coordinates [-] (IBVS features, eq. 11).
        depth: median depth under the mask [m] (Z of eq. 10's interaction matrix).
        width_n: bounding-box width in normalised image coordinates [-] (pixels / f_x): times
            ``depth``, the object's apparent width [m].
        p_c: estimated 3D point in the optical frame [m] (3,).
        p_w: the same point in the world [m] (3,).
        p_b: the same point in the base frame [m] (3,), or ``None`` if no base pose was given.
        mask: final binary mask (H, W) uint8 {0, 255} of the chosen blob (for logging; the
            vision worker sends it back only with a frame's images).
        image_px: pixels in the frame, ``W H`` (what blob fractions are taken of).
        z_low_w: the height in the world of the blob's lower edge [m] (its lowest rows'
            pixels at their depths); where an object stands on something, about that
            support's top (NaN when unavailable, or when something nearer hides the edge).
        p_low_b: that edge's point in the base frame [m] (3,), or ``None`` (as ``p_b``).
        z_top_w: the height in the world of the blob's upper edge [m] (its highest rows'
            pixels at their depths, as ``z_low_w``): an upright object's top, whatever the
            camera's pitch (NaN when unavailable, when something nearer hides the edge, or
            when the blob touches the image's top).
        p_top_b: that edge's point in the base frame [m] (3,), or ``None`` (as ``p_b``).
        face_yaw_b: the yaw of the blob's vertical faces about the vertical, relative to the
            base's heading, in ``[-pi/4, pi/4)`` [rad]: a box's sides, seen from above (NaN
            without a base pose or enough depth; meaningful for a box only).
        face_yaw_w: the same in the world [rad] (NaN as ``face_yaw_b``).
    """

    t: float
    status: DetectionStatus
    bbox: tuple[int, int, int, int] | None = None
    area_px: int = 0
    touches_border: bool = False
    u: float = float("nan")
    v: float = float("nan")
    x: float = float("nan")
    y: float = float("nan")
    depth: float = float("nan")
    width_n: float = float("nan")
    p_c: FloatArray = field(default_factory=lambda: np.full(3, np.nan))
    p_w: FloatArray = field(default_factory=lambda: np.full(3, np.nan))
    p_b: FloatArray | None = None
    mask: NDArray[np.uint8] | None = None
    image_px: int = 0
    z_low_w: float = float("nan")
    p_low_b: FloatArray | None = None
    z_top_w: float = float("nan")
    p_top_b: FloatArray | None = None
    face_yaw_b: float = float("nan")
    face_yaw_w: float = float("nan")

    @property
    def visible(self) -> bool:
        """The target is detected with a usable position."""
        return self.status is DetectionStatus.OK


class ColourDetector:
    """Blue-blob detector; buffers sized for one image size, reused across frames.

    Args:
        intrinsics: intrinsics of the frames that will be passed in.
        config: thresholds and limits.
        axis_offset_m: the 3D point is moved this far back along the viewing ray [m], from the
            median visible surface towards the object's axis: ``(sqrt(3) / 2) r`` for a
            cylinder of radius ``r`` seen side-on; 0 keeps the surface point.
    """

    def __init__(
        self,
        intrinsics: Intrinsics,
        config: DetectorConfig | None = None,
        axis_offset_m: float = 0.0,
    ) -> None:
        self.config = config or DetectorConfig()
        self.intrinsics = intrinsics
        self.axis_offset_m = axis_offset_m
        shape = (intrinsics.height, intrinsics.width)
        self._hsv = np.empty((*shape, 3), np.uint8)
        self._raw = np.empty(shape, np.uint8)
        self._tmp = np.empty(shape, np.uint8)
        self._low = np.array(self.config.hsv_low, np.uint8)
        self._high = np.array(self.config.hsv_high, np.uint8)
        k = self.config.kernel_px
        self._kernel = np.ones((k, k), np.uint8)
        widen = np.array(PROBE_WIDEN_HSV)
        top = np.array((179, 255, 255))
        self._probe_low = np.clip(self._low - widen, 0, top).astype(np.uint8)
        self._probe_high = np.clip(self._high + widen, 0, top).astype(np.uint8)

    def detect(
        self,
        frame: RgbdFrame,
        R_wb: FloatArray | None = None,
        p_wb: FloatArray | None = None,
        roi: tuple[int, int, int, int] | None = None,
    ) -> Detection:
        """Detect the target in ``frame``.

        With ``roi`` (the previous frame's bounding box), the blob is first searched in that box
        grown by ``ROI_GROW`` of its size (at least ``ROI_MIN_PX``) on every side. The result is
        kept only if the blob found there stays ``2 kernel_px`` clear of every cut edge: then
        its pixels, mask and box are those the full frame gives (the morphology only reaches
        ``kernel_px``). Otherwise the full frame is searched. The one difference: a larger
        blue blob elsewhere in the image is not considered while the tracked one stays in its
        box (tracking, not re-detection).

        Args:
            frame: RGB-D frame with the same intrinsics as the detector.
            R_wb: base orientation in the world (3, 3), optional.
            p_wb: base position in the world [m] (3,), optional (with ``R_wb``).
            roi: ``(u_min, v_min, u_max, v_max)`` inclusive pixel bounds, or None.
        """
        self._check(frame)
        if frame.region is not None:
            raise ConfigError("detect() needs a whole frame; use detect_in_roi() on a region")
        region = self.roi_region(roi) if roi is not None else None
        body = self._camera_in_base(frame, R_wb, p_wb)
        blob = None
        if region is not None:
            blob = self._blob_in_roi(frame.rgb, region, frame.depth, body)
        if blob is None:
            blob = self._largest_blob(frame.rgb, frame.depth, body)
        return self._finish(frame, blob, R_wb, p_wb)

    def _camera_in_base(
        self, frame: RgbdFrame, R_wb: FloatArray | None, p_wb: FloatArray | None
    ) -> tuple[FloatArray, FloatArray] | None:
        """The optical frame's pose in the base frame ``(R_bc, p_bc)``, when the base pose is
        given and the body's box is to be left out."""
        if R_wb is None or p_wb is None or self.config.body_box_b is None:
            return None
        return R_wb.T @ frame.R_wc, R_wb.T @ (frame.p_wc - p_wb)

    def no_blob(self, t: float) -> Detection:
        """The detection of a frame at ``t`` [s] with no pixel of the target's colour."""
        return Detection(
            t, DetectionStatus.NO_BLOB, image_px=self.intrinsics.width * self.intrinsics.height
        )

    def may_show_target(self, rgb_coarse: NDArray[np.uint8]) -> bool:
        """Whether a coarse view (:meth:`EyeInHandRenderer.render_coarse
        <sag_app.vision.renderer.EyeInHandRenderer.render_coarse>`, factor 2, before the
        camera's noise) holds any pixel in the widened colour range (``PROBE_WIDEN_HSV``).

        False means the whole frame holds no blob: a blob survives the opening only as
        ``kernel_px`` x ``kernel_px`` blocks of pixels in range (``kernel_px`` >= 3), and each
        such block holds one of the probe's samples, on the same surface.
        """
        hsv = cv2.cvtColor(rgb_coarse, cv2.COLOR_RGB2HSV)
        return bool(cv2.countNonZero(cv2.inRange(hsv, self._probe_low, self._probe_high)))

    def roi_region(self, roi: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
        """The pixels (inclusive ``u_min, v_min, u_max, v_max``) that a search in ``roi`` reads:
        the box grown by ``ROI_GROW`` of its size (at least ``ROI_MIN_PX``), inside the image."""
        u0, v0, u1, v1 = roi
        du = max(ROI_MIN_PX, int(ROI_GROW * (u1 - u0 + 1)))
        dv = max(ROI_MIN_PX, int(ROI_GROW * (v1 - v0 + 1)))
        w, h = self.intrinsics.width, self.intrinsics.height
        return max(0, u0 - du), max(0, v0 - dv), min(w - 1, u1 + du), min(h - 1, v1 + dv)

    def detect_in_roi(
        self,
        frame: RgbdFrame,
        roi: tuple[int, int, int, int],
        R_wb: FloatArray | None = None,
        p_wb: FloatArray | None = None,
    ) -> Detection | None:
        """:meth:`detect` with ``roi`` when its region of interest settles the result, else
        None (then the full frame must be searched).

        It reads only the pixels of :meth:`roi_region`, so ``frame`` may be a frame rendered
        there alone (``frame.region`` covering it): the result is then the one :meth:`detect`
        gives on the whole frame.
        """
        self._check(frame)
        region = self.roi_region(roi)
        if frame.region is not None:
            (u0, v0, u1, v1), (r0, s0, r1, s1) = region, frame.region
            if u0 < r0 or v0 < s0 or u1 > r1 or v1 > s1:
                raise ConfigError(f"frame region {frame.region} misses the ROI {region}")
        blob = self._blob_in_roi(frame.rgb, region, frame.depth,
                                 self._camera_in_base(frame, R_wb, p_wb))  # fmt: skip
        return None if blob is None else self._finish(frame, blob, R_wb, p_wb)

    def _check(self, frame: RgbdFrame) -> None:
        if frame.intrinsics != self.intrinsics:
            raise ConfigError(f"frame intrinsics {frame.intrinsics} != {self.intrinsics}")

    def _finish(
        self,
        frame: RgbdFrame,
        blob: tuple[NDArray[np.uint8], tuple[int, int, int, int], int] | None,
        R_wb: FloatArray | None,
        p_wb: FloatArray | None,
    ) -> Detection:
        """The detection of ``blob`` (None: no blob) in ``frame``."""
        h, w = frame.rgb.shape[:2]
        if blob is None:
            return self.no_blob(frame.t)
        mask, bbox, area = blob
        border = bbox[0] == 0 or bbox[1] == 0 or bbox[2] == w - 1 or bbox[3] == h - 1
        # the blob's fields, shared by every outcome below; the status is replaced as needed
        blob_only = Detection(
            frame.t, DetectionStatus.TOO_SMALL, bbox, area, bool(border), mask=mask,
            image_px=h * w,
        )  # fmt: skip
        if area < self.config.min_area_px:
            return blob_only
        if border and self.config.reject_border:
            return replace(blob_only, status=DetectionStatus.TOUCHES_BORDER)
        z = self._median_depth(frame.depth, mask, bbox)
        if not np.isfinite(z):
            return replace(blob_only, status=DetectionStatus.NO_DEPTH)
        if z < self.config.min_depth_m:
            return replace(blob_only, status=DetectionStatus.TOO_CLOSE, depth=z)
        return self._located(frame, blob_only, bbox, z, R_wb, p_wb)

    def _largest_blob(
        self,
        rgb: NDArray[np.uint8],
        depth: NDArray[np.float32] | None = None,
        body: tuple[FloatArray, FloatArray] | None = None,
    ) -> tuple[NDArray[np.uint8], tuple[int, int, int, int], int] | None:
        """Threshold, clean up and keep the target's 8-connected component (:meth:`_segment`)."""
        found = self._segment(rgb, self._hsv, self._raw, self._tmp, depth, body)
        if found is None:
            return None
        labels, best, (left, top, bw, bh, area), (ox, oy) = found
        mask = np.zeros(rgb.shape[:2], np.uint8)
        lh, lw = labels.shape
        mask[oy : oy + lh, ox : ox + lw][labels == best] = 255
        return mask, (left, top, left + bw - 1, top + bh - 1), area

    def _blob_in_roi(
        self,
        rgb: NDArray[np.uint8],
        region: tuple[int, int, int, int],
        depth: NDArray[np.float32] | None = None,
        body: tuple[FloatArray, FloatArray] | None = None,
    ) -> tuple[NDArray[np.uint8], tuple[int, int, int, int], int] | None:
        """The largest blob inside ``region`` (a grown ROI, :meth:`roi_region`), or None if it
        may differ from the full frame's (it comes within ``2 kernel_px`` of a cut edge) or
        there is none."""
        h, w = rgb.shape[:2]
        u0, v0, u1, v1 = region
        sub = np.ascontiguousarray(rgb[v0 : v1 + 1, u0 : u1 + 1])
        shape = sub.shape[:2]
        hsv = np.empty((*shape, 3), np.uint8)
        raw, tmp = np.empty(shape, np.uint8), np.empty(shape, np.uint8)
        sub_depth = None if depth is None else depth[v0 : v1 + 1, u0 : u1 + 1]
        found = self._segment(sub, hsv, raw, tmp, sub_depth, body, (u0, v0))
        if found is None:
            return None
        labels, best, (left, top, bw, bh, area), (ox, oy) = found
        clear = 2 * self.config.kernel_px
        sh, sw = shape
        if (
            (u0 > 0 and left < clear)
            or (v0 > 0 and top < clear)
            or (u1 < w - 1 and left + bw - 1 > sw - 1 - clear)
            or (v1 < h - 1 and top + bh - 1 > sh - 1 - clear)
        ):
            return None
        mask = np.zeros((h, w), np.uint8)
        lh, lw = labels.shape
        mask[v0 + oy : v0 + oy + lh, u0 + ox : u0 + ox + lw][labels == best] = 255
        return mask, (u0 + left, v0 + top, u0 + left + bw - 1, v0 + top + bh - 1), area

    def _segment(
        self,
        rgb: NDArray[np.uint8],
        hsv: NDArray[np.uint8],
        raw: NDArray[np.uint8],
        tmp: NDArray[np.uint8],
        depth: NDArray[np.float32] | None = None,
        body: tuple[FloatArray, FloatArray] | None = None,
        corner: tuple[int, int] = (0, 0),
    ) -> tuple[NDArray[np.int32], int, tuple[int, int, int, int, int], tuple[int, int]] | None:
        """Colour threshold, opening + closing, the target's 8-connected component (the
        largest, or by size among several, :attr:`DetectorConfig.target_size_m`; ``depth``
        aligned with ``rgb``; the blobs in the robot's own body left out with ``body``, the
        camera's pose in the base, :attr:`DetectorConfig.body_box_b`; ``rgb``'s pixel (0, 0)
        is the image's ``corner``): the labels of a rectangle holding every blob, the chosen
        one's label, its (left, top, width, height, area) in ``rgb``'s pixels and the
        rectangle's origin ``(u, v)``; None if there is no blob."""
        cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV, dst=hsv)
        cv2.inRange(hsv, self._low, self._high, dst=raw)
        # an empty mask stays empty through both morphologies: no blob, without them
        if not cv2.countNonZero(raw):
            return None
        cv2.morphologyEx(raw, cv2.MORPH_OPEN, self._kernel, dst=tmp)
        if not cv2.countNonZero(tmp):
            return None
        cv2.morphologyEx(tmp, cv2.MORPH_CLOSE, self._kernel, dst=raw)
        # Every blob lies in the bounding rectangle of the mask's pixels: only it is labelled
        # (on the full frame, labelling the whole image costs more than the rest together).
        # Its origin is rounded down to even pixels, so the labelling's 2 x 2 blocks and scan
        # order, hence the labels' numbering, are those of the whole image.
        ox, oy, cw, ch = cv2.boundingRect(raw)
        if cw == 0:
            return None
        cw, ch, ox, oy = cw + (ox & 1), ch + (oy & 1), ox & ~1, oy & ~1
        n, labels, stats, _ = cv2.connectedComponentsWithStats(
            raw[oy : oy + ch, ox : ox + cw], connectivity=8
        )
        if n <= 1:
            return None
        if depth is not None and body is not None:
            stats = stats.copy()
            shift = (corner[0] + ox, corner[1] + oy)
            for k in self._body_blobs(labels, stats, depth[oy : oy + ch, ox : ox + cw], body,
                                      shift):  # fmt: skip
                stats[k, cv2.CC_STAT_AREA] = 0  # never chosen, below every min_area_px
            if not stats[1:, cv2.CC_STAT_AREA].any():
                return None
        if depth is not None:
            stats = self._drop_behind(labels, stats, depth[oy : oy + ch, ox : ox + cw])
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        if depth is not None and self.config.target_size_m is not None:
            best = self._by_size(labels, stats, depth[oy : oy + ch, ox : ox + cw], best)
        left, top, bw, bh, area = (int(s) for s in stats[best])
        return labels, best, (ox + left, oy + top, bw, bh, area), (ox, oy)

    def _drop_behind(
        self, labels: NDArray[np.int32], stats: NDArray[np.int32], depth: NDArray[np.float32]
    ) -> NDArray[np.int32]:
        """Keep of each blob (of at least ``min_area_px``) whose valid depths leave a gap of
        :func:`depth_gap_m` empty only its part before the gap: two objects of one colour,
        one behind the other, are one blob in the colour mask (a mug 12 cm behind a bottle
        of its colour, the room sweep). What shows of the one behind is its edges around the
        one in front, its centre not measurable from them: its pixels leave the blob (label 0
        in ``labels``, in place), and the stats returned hold the nearer part's box and area.
        The pixels without a valid depth stay; a part under ``min_area_px`` pixels with a
        depth leaves the blob whole. (Kept as a blob of its own, the part behind a can held
        the size cue over the can, cut at the image's border, in the room sweep.)"""
        out = stats
        min_px = self.config.min_area_px
        for k in range(1, len(stats)):
            left, top, bw, bh, area = (int(v) for v in stats[k])
            if area < 2 * min_px:
                continue
            box = (slice(top, top + bh), slice(left, left + bw))
            mine = labels[box] == k
            d = depth[box][mine]
            d = d[(d > 0.0) & (d < self.config.max_depth_m)]
            if d.size < 2 * min_px:
                continue
            near = float(d.min())
            cut = _depth_cut(d, near, depth_gap_m(near))
            if cut is None:
                continue
            far = mine & (depth[box] > cut)
            n_far = int(np.count_nonzero(far))
            if n_far < min_px or d.size - n_far < min_px:
                continue
            if out is stats:
                out = stats.copy()
            labels[box][far] = 0
            rows, cols = np.nonzero(mine & ~far)
            out[k, :5] = (left + cols.min(), top + rows.min(), int(np.ptp(cols)) + 1,
                          int(np.ptp(rows)) + 1, rows.size)  # fmt: skip
        return out

    def _body_blobs(
        self,
        labels: NDArray[np.int32],
        stats: NDArray[np.int32],
        depth: NDArray[np.float32],
        body: tuple[FloatArray, FloatArray],
        shift: tuple[int, int],
    ) -> list[int]:
        """The labels of the blobs (of at least ``min_area_px``) whose point, in the base
        frame, lies in :attr:`DetectorConfig.body_box_b`; ``shift``: the image pixel of the
        labels' (0, 0)."""
        assert self.config.body_box_b is not None
        (x0, x1), (y0, y1), (z0, z1) = self.config.body_box_b
        R_bc, p_bc = body
        out = []
        for k in range(1, len(stats)):
            left, top, bw, bh, area = (int(v) for v in stats[k])
            if area < self.config.min_area_px:
                continue
            z = self._blob_depth(labels, depth, k, (left, top, bw, bh))
            if not math.isfinite(z) or z < self.config.min_depth_m:
                continue  # too close to locate: in the hand, not a leg
            u = shift[0] + left + 0.5 * (bw - 1)
            v = shift[1] + top + 0.5 * (bh - 1)
            x, y = self.intrinsics.pixel_to_normalised(u, v)
            p_b = R_bc @ np.array([x * z, y * z, z]) + p_bc
            if x0 < p_b[0] < x1 and y0 < p_b[1] < y1 and z0 < p_b[2] < z1:
                out.append(k)
        return out

    def _blob_depth(
        self,
        labels: NDArray[np.int32],
        depth: NDArray[np.float32],
        k: int,
        box: tuple[int, int, int, int],
    ) -> float:
        """The median valid depth [m] under blob ``k`` (its ``left, top, width, height``)."""
        left, top, bw, bh = box
        sl = (slice(top, top + bh), slice(left, left + bw))
        d = depth[sl][labels[sl] == k]
        d = d[(d > 0.0) & (d < self.config.max_depth_m)]
        return float(np.median(d)) if d.size else float("nan")

    def _by_size(
        self, labels: NDArray[np.int32], stats: NDArray[np.int32], depth: NDArray[np.float32],
        largest: int,
    ) -> int:  # fmt: skip
        """Among the blobs of at least ``min_area_px``, the largest in front of the camera
        (:attr:`DetectorConfig.target_size_m`), else the label whose metric size is nearest
        the target's (``largest`` when there is only one, or no depth under the others)."""
        big = [
            k for k in range(1, len(stats)) if stats[k, cv2.CC_STAT_AREA] >= self.config.min_area_px
        ]
        if len(big) < 2:
            return largest
        assert self.config.target_size_m is not None
        w_t, h_t = self.config.target_size_m
        near_px = NEAR_AREA_FRACTION * self.intrinsics.width * self.intrinsics.height
        best, best_score = largest, math.inf
        near, near_area = 0, 0
        for k in big:
            left, top, bw, bh, area = (int(v) for v in stats[k])
            box = (slice(top, top + bh), slice(left, left + bw))
            d = depth[box][labels[box] == k]
            d = d[(d > 0.0) & (d < self.config.max_depth_m)]
            z = float(np.median(d)) if d.size else math.nan
            if (z < self.config.min_depth_m or (not d.size and area >= near_px)) and (
                area > near_area
            ):
                near, near_area = k, area
            if not d.size:
                continue
            w_m, h_m = bw * z / self.intrinsics.fx, bh * z / self.intrinsics.fy
            score = abs(math.log(w_m / w_t)) + abs(math.log(h_m / h_t))
            if score < best_score:
                best, best_score = k, score
        return near or best

    def _median_depth(
        self,
        depth: NDArray[np.float32],
        mask: NDArray[np.uint8],
        bbox: tuple[int, int, int, int],
    ) -> float:
        """Median of the valid depths (0 < d < max_depth_m) under the mask (inside ``bbox``);
        NaN if none."""
        u0, v0, u1, v1 = bbox
        d = depth[v0 : v1 + 1, u0 : u1 + 1][mask[v0 : v1 + 1, u0 : u1 + 1] > 0]
        d = d[(d > 0.0) & (d < self.config.max_depth_m)]
        return float(np.median(d)) if d.size else float("nan")

    @staticmethod
    def _occluded_below(
        depth: NDArray[np.float32], bbox: tuple[int, int, int, int], z: float
    ) -> bool:
        """Whether the blob's lower edge may be something else's: the valid depths in a small
        window just below its bbox, on its centre column, are nearer than ``z`` by more than
        :data:`OCCLUDER_NEARER_M` (the robot's own front hides the lower part of an object
        far ahead), or there is none to tell (the image's edge, or a depth hole)."""
        rows = (bbox[3] + BELOW_ROWS[0], bbox[3] + BELOW_ROWS[1])
        return ColourDetector._nearer_beside(depth, bbox, rows, z)

    @staticmethod
    def _occluded_above(
        depth: NDArray[np.float32], bbox: tuple[int, int, int, int], z: float
    ) -> bool:
        """As :meth:`_occluded_below`, for the rows just above the blob's bbox (its top may be
        something nearer's lower edge)."""
        rows = (bbox[1] - BELOW_ROWS[1], bbox[1] - BELOW_ROWS[0])
        return ColourDetector._nearer_beside(depth, bbox, rows, z)

    @staticmethod
    def _nearer_beside(
        depth: NDArray[np.float32],
        bbox: tuple[int, int, int, int],
        rows: tuple[int, int],
        z: float,
    ) -> bool:
        """Whether the valid depths in rows ``[v0, v1)`` (cut at the image's top), on the
        bbox's centre column, are nearer than ``z`` by more than :data:`OCCLUDER_NEARER_M`,
        or there is none to tell."""
        u = (bbox[0] + bbox[2]) // 2
        v0, v1 = max(0, rows[0]), max(0, rows[1])
        window = depth[v0:v1, max(0, u - BELOW_HALF_COLS) : u + BELOW_HALF_COLS + 1]
        d = window[window > 0.0]
        return not d.size or float(np.median(d)) < z - OCCLUDER_NEARER_M

    def _lower_edge(
        self, frame: RgbdFrame, mask: NDArray[np.uint8], bbox: tuple[int, int, int, int]
    ) -> FloatArray | None:
        """The blob's lower edge in the optical frame [m] (3,): the median, coordinate by
        coordinate, of the mask's pixels in its lowest :data:`LOW_EDGE_ROWS` rows, each
        back-projected at its own depth (the median depth would put them too high: a camera
        looking down sees an object's foot farther than its middle); None without a valid
        depth there."""
        u0, _, u1, v1 = bbox
        v0 = max(bbox[1], v1 - LOW_EDGE_ROWS + 1)
        return self._edge_point(frame, mask, (u0, v0, u1, v1))

    def _upper_edge(
        self, frame: RgbdFrame, mask: NDArray[np.uint8], bbox: tuple[int, int, int, int]
    ) -> FloatArray | None:
        """The blob's upper edge in the optical frame [m] (3,), as :meth:`_lower_edge` for its
        highest :data:`LOW_EDGE_ROWS` rows."""
        u0, v0, u1, _ = bbox
        v1 = min(bbox[3], v0 + LOW_EDGE_ROWS - 1)
        return self._edge_point(frame, mask, (u0, v0, u1, v1))

    def _edge_point(
        self, frame: RgbdFrame, mask: NDArray[np.uint8], rows_box: tuple[int, int, int, int]
    ) -> FloatArray | None:
        """The median point, coordinate by coordinate, of the mask's pixels in ``rows_box``
        (``u0, v0, u1, v1``), each back-projected at its own depth; None without a valid one."""
        u0, v0, u1, v1 = rows_box
        rows, cols = np.nonzero(mask[v0 : v1 + 1, u0 : u1 + 1])
        d = frame.depth[v0 + rows, u0 + cols].astype(np.float64)
        ok = (d > 0.0) & (d < self.config.max_depth_m)
        if not ok.any():
            return None
        k, d = self.intrinsics, d[ok]
        x = (u0 + cols[ok] - k.cx) / k.fx
        y = (v0 + rows[ok] - k.cy) / k.fy
        return np.array([np.median(x * d), np.median(y * d), np.median(d)])

    @staticmethod
    def _edge_in_world(
        frame: RgbdFrame,
        edge_c: FloatArray | None,
        R_wb: FloatArray | None,
        p_wb: FloatArray | None,
    ) -> tuple[float, FloatArray | None]:
        """An edge point in the optical frame (:meth:`_edge_point`; None: none) as its height
        in the world [m] (NaN without it) and its point in the base frame (None without it or
        without a base pose)."""
        if edge_c is None:
            return float("nan"), None
        edge_w = frame.p_wc + frame.R_wc @ edge_c
        edge_b = None if R_wb is None or p_wb is None else R_wb.T @ (edge_w - p_wb)
        return float(edge_w[2]), edge_b

    def _located(
        self,
        frame: RgbdFrame,
        blob_only: Detection,
        bbox: tuple[int, int, int, int],
        z: float,
        R_wb: FloatArray | None,
        p_wb: FloatArray | None,
    ) -> Detection:
        """Fill the geometric fields of a successful detection."""
        u = 0.5 * (bbox[0] + bbox[2])
        v = 0.5 * (bbox[1] + bbox[3])
        x, y = self.intrinsics.pixel_to_normalised(u, v)
        p_c = np.array([x * z, y * z, z])
        if self.axis_offset_m != 0.0:
            p_c += self.axis_offset_m * p_c / np.linalg.norm(p_c)
        p_w = frame.p_wc + frame.R_wc @ p_c
        low_c, top_c, mask = None, None, blob_only.mask
        if mask is not None and not self._occluded_below(frame.depth, bbox, z):
            low_c = self._lower_edge(frame, mask, bbox)
        if mask is not None and bbox[1] > 0 and not self._occluded_above(frame.depth, bbox, z):
            top_c = self._upper_edge(frame, mask, bbox)
        z_low, low_b = self._edge_in_world(frame, low_c, R_wb, p_wb)
        z_top, top_b = self._edge_in_world(frame, top_c, R_wb, p_wb)
        p_b, yaw_b, yaw_w = None, math.nan, math.nan
        if R_wb is not None and p_wb is not None:
            p_b = R_wb.T @ (p_w - p_wb)
            if self.config.faces:
                yaw_w = self._face_yaw(frame, mask, bbox)
                yaw_b = wrap_quarter(yaw_w - yaw_of(R_wb))
        return replace(
            blob_only,
            status=DetectionStatus.OK,
            u=u,
            v=v,
            x=x,
            y=y,
            depth=z,
            width_n=(bbox[2] - bbox[0] + 1) / self.intrinsics.fx,
            p_c=p_c,
            p_w=p_w,
            p_b=p_b,
            z_low_w=z_low,
            p_low_b=low_b,
            z_top_w=z_top,
            p_top_b=top_b,
            face_yaw_b=yaw_b,
            face_yaw_w=yaw_w,
        )

    def _face_yaw(
        self, frame: RgbdFrame, mask: NDArray[np.uint8] | None, bbox: tuple[int, int, int, int]
    ) -> float:
        """The yaw [rad] of the blob's vertical faces in the world, in ``[-pi/4, pi/4)``.

        The mask's pixels (every :data:`FACE_STRIDE_PX`-th row and column, fewer where the
        blob is narrow: at least :data:`FACE_MIN_COLUMNS` columns), back-projected at
        their own depths and seen from above, trace each image row across the object: one
        face, or two meeting at a corner. Each row is split at its point farthest from the
        chord between its ends where that is more than :data:`FACE_CORNER_M` off it; the
        chords of its one or two faces, weighted by their lengths, are averaged modulo a
        quarter turn (two faces of a box agree there). Chords over a face, not neighbouring
        pixels: the depth's millimetre steps turn a 2 mm step's direction by up to 25 deg.
        NaN with fewer than :data:`FACE_MIN_POINTS` valid depths or no chord."""
        if mask is None:
            return math.nan
        u0, v0, u1, v1 = bbox
        step = max(1, min(FACE_STRIDE_PX, (u1 - u0 + 1) // FACE_MIN_COLUMNS))
        rows, cols = np.nonzero(mask[v0 : v1 + 1 : step, u0 : u1 + 1 : step])
        rows, cols = v0 + step * rows, u0 + step * cols
        d = frame.depth[rows, cols].astype(np.float64)
        ok = (d > 0.0) & (d < self.config.max_depth_m)
        if int(np.count_nonzero(ok)) < FACE_MIN_POINTS:
            return math.nan
        k, d, rows, cols = self.intrinsics, d[ok], rows[ok], cols[ok]
        p_c = np.stack(((cols - k.cx) / k.fx * d, (rows - k.cy) / k.fy * d, d))
        xy = (frame.R_wc[:2] @ p_c).T  # row-major: each image row's points left to right
        starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        ends = np.r_[starts[1:], rows.size] - 1
        group = np.repeat(np.arange(starts.size), ends - starts + 1)
        a, b = xy[starts], xy[ends]
        ab = b - a
        span = np.hypot(ab[:, 0], ab[:, 1])
        rel = xy - a[group]
        off = np.abs(ab[group, 0] * rel[:, 1] - ab[group, 1] * rel[:, 0]) / np.maximum(
            span[group], 1e-9
        )
        worst = np.maximum.reduceat(off, starts)
        at_worst = np.where(off == worst[group], np.arange(off.size), off.size)
        corner = np.minimum.reduceat(at_worst, starts)  # each row's first point at its maximum
        bent = worst > FACE_CORNER_M
        c = xy[corner]
        chords = np.concatenate((np.where(bent[:, None], c - a, ab), (b - c)[bent]))
        length = np.hypot(chords[:, 0], chords[:, 1])
        keep = length >= FACE_MIN_CHORD_M
        if not keep.any():
            return math.nan
        four = 4.0 * np.arctan2(chords[keep, 1], chords[keep, 0])
        w = length[keep]
        return wrap_quarter(0.25 * math.atan2(float(w @ np.sin(four)), float(w @ np.cos(four))))
