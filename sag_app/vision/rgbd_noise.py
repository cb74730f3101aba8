"""A D435i-class RGB-D camera's imperfections applied to rendered frames, and its frame timing.

:class:`RgbdNoise` turns a rendered frame (uint8 RGB, z-depth in metres) into what the camera
would deliver:

* **depth** (:class:`~sag_app.vision.rgbd_noise_params.DepthNoiseParams`): the ideal depth is
  turned into disparity ``d = f B / z`` [px of the depth imager]; pixels are invalid (0) where
  ``z`` is outside ``[min_z, max_z]``, within ``edge_band_px`` of a disparity jump of more than
  ``edge_jump_px`` between neighbours (stereo matching fails at occlusion edges), and on
  foreground structures narrower than ``thin_px`` (a grey opening of the disparity removes
  them); the disparity gets Gaussian noise of RMS ``subpixel_px``, correlated over
  ``correlation_px``, and goes back to depth, quantised to ``unit_m``. To first order the
  depth RMS error is Intel's ``sigma_z = z^2 sigma_d / (f B)``.
* **colour** (:class:`~sag_app.vision.rgbd_noise_params.RgbNoiseParams`): each channel gets
  ``gain exposure I + gain sqrt(read^2 + shot exposure I) n``, rounded and clipped to 8 bits.

:class:`FrameTiming` says, per frame index, whether a frame is dropped or how many frame periods
late it arrives.

Determinism: frame ``k``'s draws come from ``np.random.default_rng([seed, k, stream])`` only,
so a worker process that renders any subset of frames gives the same bits. Speed (≤ 2 ms a
640 x 480 frame): drawing ~1.2 M Gaussian numbers a frame would alone cost ~5 ms, so the unit
noise is drawn once per seed into pools (a correlated depth field 128 px taller and wider
than the image, a colour pool of one image plus 3 x 2^16 samples), and frame ``k`` uses a window
of each at offsets drawn from its generator. A pixel therefore sees a different pool sample in
every frame unless two frames draw the same offset (1 in 16 641 for depth, 1 in 196 609 for
colour), but the noise of two frames is the same
field shifted: independent for detection, not for statistics pooled over many frames and
pixels at once. Because the noise at a pixel does not depend on its neighbours' *values*, a
region-of-interest frame gets, pixel for pixel, the whole frame's noise; only the invalid-pixel
tests look at neighbours, up to :attr:`RgbdNoise.reach_px` away.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

import cv2
import numpy as np
from numpy.typing import NDArray

from sag_app.errors import ConfigError
from sag_app.vision.camera_model import RgbdFrame
from sag_app.vision.rgbd_noise_params import CameraNoiseParams, DepthNoiseParams, RgbNoiseParams

__all__ = ["FrameFate", "FrameTiming", "RgbdNoise", "sigma_z"]

Region = tuple[int, int, int, int]
F32 = NDArray[np.float32]
U8 = NDArray[np.uint8]
U16 = NDArray[np.uint16]
POOL_SHIFT_PX = 128  # a depth pool is this much taller and wider than the image
RGB_POOL_SHIFTS = 3 * 2**16  # a colour pool holds this many samples more than an image
MAX_DISPARITY_STEPS = 1024  # the disparity is held in steps of at least 1/1024 px


class _Stream(enum.IntEnum):
    """Independent random streams: changing one model leaves the others' draws alone."""

    DEPTH_POOL = 0
    RGB_POOL = 1
    DEPTH = 2
    RGB = 3
    TIMING = 4


def sigma_z(z_m: NDArray[np.floating] | float, depth: DepthNoiseParams) -> NDArray[np.float64]:
    """Depth RMS error ``z^2 sigma_d / (f B)`` [m] at depths ``z_m`` [m] (Intel D400 tuning
    white paper, "Depth RMS error")."""
    z = np.asarray(z_m, dtype=np.float64)
    return z * z * (depth.subpixel_px / (depth.focal_px * depth.baseline_m))


def _rng(seed: int, index: int, stream: _Stream) -> np.random.Generator:
    if index < 0:
        raise ConfigError(f"frame index must be >= 0, got {index}")
    return np.random.default_rng([seed, index, int(stream)])


def _unit_gaussian_filter(noise: NDArray[np.float32], sigma_px: float) -> NDArray[np.float32]:
    """``noise`` (white, unit variance) blurred by a Gaussian of ``sigma_px`` and rescaled to
    unit variance again (a linear filter's output variance is the sum of its squared taps)."""
    if sigma_px <= 0.0:
        return noise
    k = cv2.getGaussianKernel(2 * int(np.ceil(3.0 * sigma_px)) + 1, sigma_px).ravel()
    gain = float(np.sum(k**2))  # per axis; separable: the 2D sum of squares is gain^2
    out = cv2.sepFilter2D(noise, cv2.CV_32F, k, k, borderType=cv2.BORDER_REFLECT)
    out *= np.float32(1.0 / gain)
    return out


class RgbdNoise:
    """Applies the camera's depth and colour imperfections to rendered images of one size.

    Args:
        params: the ``[camera_noise]`` parameters.
        width: image width W [px].
        height: image height H [px].
    """

    def __init__(self, params: CameraNoiseParams, width: int, height: int) -> None:
        if width <= 0 or height <= 0:
            raise ConfigError(f"image size must be positive, got {width}x{height}")
        self.params = params
        self.width, self.height = width, height
        self._ideal = params.ideal
        if self._ideal:
            return
        self._depth = _DepthModel(params.depth, params.seed, width, height)
        self._rgb = _RgbModel(params.rgb, params.seed, width, height)

    @property
    def reach_px(self) -> int:
        """How far [px] the invalid-pixel tests look: a region-of-interest frame's depth equals
        the whole frame's at pixels at least this far inside the region's cut edges."""
        return 0 if self._ideal else self._depth.reach_px

    def depth(
        self, depth_m: NDArray[np.floating], frame_index: int, region: Region | None = None
    ) -> NDArray[np.float32]:
        """The depth image the camera would report for frame ``frame_index``.

        Args:
            depth_m: rendered z-depth (H, W) float32 or float64 [m]; > 0 inside ``region``.
            frame_index: frame number k >= 0 (selects the noise).
            region: ``(u_min, v_min, u_max, v_max)`` inclusive: only these pixels are read and
                written (elsewhere the result is 0). None: the whole image.

        Returns:
            A fresh (H, W) float32 array [m], 0 at invalid pixels.
        """
        self._check(depth_m.shape, (self.height, self.width), region)
        if self._ideal:
            return np.array(depth_m, dtype=np.float32)
        return self._depth.apply(depth_m, frame_index, region)

    def rgb(
        self, rgb: NDArray[np.uint8], frame_index: int, region: Region | None = None
    ) -> NDArray[np.uint8]:
        """The colour image the camera would deliver for frame ``frame_index``.

        Args:
            rgb: rendered colour image (H, W, 3) uint8.
            frame_index: frame number k >= 0 (selects the noise).
            region: as in :meth:`depth`.

        Returns:
            A fresh (H, W, 3) uint8 array.
        """
        self._check(rgb.shape, (self.height, self.width, 3), region)
        if rgb.dtype != np.uint8:
            raise ConfigError(f"rgb must be uint8, got {rgb.dtype}")
        if self._ideal:
            return np.array(rgb)
        return self._rgb.apply(rgb, frame_index, region)

    def mean_rgb(self, rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The colour the camera delivers on average for rendered ``rgb`` (any size): the
        exposure and gain applied, rounded and clipped to 8 bits; no noise."""
        if self._ideal or self._rgb.unit_mean:
            return rgb
        return self._rgb.mean_of(rgb)

    def frame(self, frame: RgbdFrame, frame_index: int) -> RgbdFrame:
        """``frame`` with noisy images (read-only, as the renderer's), the same pose and time."""
        rgb = self.rgb(frame.rgb, frame_index, frame.region)
        depth = self.depth(frame.depth, frame_index, frame.region)
        rgb.flags.writeable = False
        depth.flags.writeable = False
        return replace(frame, rgb=rgb, depth=depth)

    @staticmethod
    def _check(shape: tuple[int, ...], expected: tuple[int, ...], region: Region | None) -> None:
        if shape != expected:
            raise ConfigError(f"image shape {shape} != the noise model's {expected}")
        if region is not None:
            u0, v0, u1, v1 = region
            if not (0 <= u0 <= u1 < expected[1] and 0 <= v0 <= v1 < expected[0]):
                raise ConfigError(f"region {region} is not inside the {expected[1]}x"
                                  f"{expected[0]} image")  # fmt: skip


def _window(region: Region | None, width: int, height: int) -> tuple[slice, slice]:
    """Row and column slices of ``region`` (None: the whole image)."""
    u0, v0, u1, v1 = region if region is not None else (0, 0, width - 1, height - 1)
    return slice(v0, v1 + 1), slice(u0, u1 + 1)


class _DepthModel:
    """Invalid pixels and disparity noise (see the module docstring); buffers for one size.

    Everything runs on the disparity as uint16 in steps of ``1 / steps`` px, the finest step
    that holds min-Z's disparity (``steps`` ≈ 525 for the defaults: 0.04 % of the disparity
    at 10 m, far below the noise), where OpenCV's arithmetic and morphology are about twice
    as fast as in float. The noise pool is kept as its positive and negative parts, added and
    subtracted with saturation.
    """

    def __init__(self, p: DepthNoiseParams, seed: int, width: int, height: int) -> None:
        self.p, self.seed = p, seed
        self.width, self.height = width, height
        fb = p.focal_px * p.baseline_m  # [px m]: d = fb / z
        steps = min(MAX_DISPARITY_STEPS, int(np.iinfo(np.uint16).max * p.min_z_m / fb))
        self._fbs = fb * steps  # d16 = fbs / z
        self._d_range = (int(np.ceil(self._fbs / p.max_z_m)), int(self._fbs / p.min_z_m))
        self._edge16 = int(round(p.edge_jump_px * steps))
        self._thin16 = int(round(p.thin_jump_px * steps))
        rng = np.random.default_rng([seed, int(_Stream.DEPTH_POOL)])
        shape = (height + POOL_SHIFT_PX, width + POOL_SHIFT_PX)
        unit = _unit_gaussian_filter(rng.standard_normal(shape, dtype=np.float32),
                                     p.correlation_px)  # fmt: skip
        noise = np.rint(unit * (p.subpixel_px * steps))
        self._pos = np.clip(noise, 0, None).astype(np.uint16)
        self._neg = np.clip(-noise, 0, None).astype(np.uint16)
        self._k3 = np.ones((3, 3), np.uint8)
        band = 2 * p.edge_band_px - 1
        self._band = np.ones((band, band), np.uint8) if band > 1 else None
        # A pixel above its 3 x 3 opening by more than thin_jump has, in the 3 x 3 window
        # centred on it, a neighbour lower by as much: with an edge band and thin_jump >=
        # edge_jump the edge test has already cleared it, and the thin test is skipped.
        covered = p.thin_px <= 3 and p.edge_band_px > 0 and p.thin_jump_px >= p.edge_jump_px
        thin = p.thin_px > 1 and not covered
        self._thin = np.ones((p.thin_px, p.thin_px), np.uint8) if thin else None
        self._d, self._lo, self._hi = (np.empty((height, width), np.uint16) for _ in range(3))
        self._valid, self._bad = (np.empty((height, width), np.uint8) for _ in range(2))
        self._ones = np.ones((height, width), np.uint16)

    @property
    def reach_px(self) -> int:
        thin = 2 * (self.p.thin_px // 2) if self._thin is not None else 0
        return max(self.p.edge_band_px, thin)

    def apply(
        self, depth_m: NDArray[np.floating], index: int, region: Region | None
    ) -> NDArray[np.float32]:
        rows, cols = _window(region, self.width, self.height)
        z = np.asarray(depth_m[rows, cols], dtype=np.float32)
        h, w = z.shape
        d, lo, hi = self._d[:h, :w], self._lo[:h, :w], self._hi[:h, :w]
        valid, bad = self._valid[:h, :w], self._bad[:h, :w]
        cv2.divide(self._fbs, z, dst=d, dtype=cv2.CV_16U)  # rounds and saturates
        cv2.inRange(d, *self._d_range, dst=valid)
        self._invalidate(d, lo, hi, valid, bad)
        oy, ox = _rng(self.seed, index, _Stream.DEPTH).integers(
            0, POOL_SHIFT_PX, size=2, endpoint=True
        )
        window = (slice(oy + rows.start, oy + rows.stop), slice(ox + cols.start, ox + cols.stop))
        cv2.add(d, self._pos[window], dst=d)
        cv2.subtract(d, self._neg[window], dst=d)
        out = np.zeros((self.height, self.width), np.float32)
        self._to_depth(d, valid, lo, bad, out[rows, cols])
        return out

    def _invalidate(self, d: U16, lo: U16, hi: U16, valid: U8, bad: U8) -> None:
        """Clear ``valid`` near disparity jumps and on thin foreground structures."""
        p = self.p
        cv2.erode(d, self._k3, dst=lo, borderType=cv2.BORDER_REPLICATE)
        if p.edge_band_px > 0:  # the 3 x 3 window spans a jump: 1 px each side, then the band
            cv2.dilate(d, self._k3, dst=hi, borderType=cv2.BORDER_REPLICATE)
            cv2.subtract(hi, lo, dst=hi)
            cv2.compare(hi, self._edge16, cv2.CMP_GT, dst=bad)
            if self._band is not None:
                cv2.dilate(bad, self._band, dst=bad)
            cv2.subtract(valid, bad, dst=valid)
        if self._thin is not None:  # above its grey opening: narrower than the kernel
            if self._thin.shape[0] == 3:
                cv2.dilate(lo, self._k3, dst=hi, borderType=cv2.BORDER_REPLICATE)
            else:
                cv2.morphologyEx(
                    d, cv2.MORPH_OPEN, self._thin, dst=hi, borderType=cv2.BORDER_REPLICATE
                )
            cv2.subtract(d, hi, dst=hi)
            cv2.compare(hi, self._thin16, cv2.CMP_GT, dst=bad)
            cv2.subtract(valid, bad, dst=valid)

    def _to_depth(self, d: U16, valid: U8, work: U16, bad: U8, out: F32) -> None:
        """Noisy disparity ``d`` → depth [m] into ``out``, 0 where not ``valid``, quantised to
        ``unit_m``; ``work`` and ``bad`` are scratch of ``d``'s shape."""
        cv2.bitwise_not(valid, dst=bad)
        unit = self.p.unit_m
        if unit > 0.0:
            cv2.divide(self._fbs / unit, d, dst=work, dtype=cv2.CV_16U)  # rounds, saturates
            cv2.subtract(work, work, dst=work, mask=bad)  # x - x = 0 where invalid
            ones = self._ones[: d.shape[0], : d.shape[1]]
            cv2.multiply(work, ones, dst=out, scale=unit, dtype=cv2.CV_32F)
        else:
            cv2.divide(self._fbs, d, dst=out, dtype=cv2.CV_32F)
            cv2.subtract(out, out, dst=out, mask=bad)


class _RgbModel:
    """Signal-dependent Gaussian sensor noise through 256-entry tables; buffers for one size."""

    def __init__(self, p: RgbNoiseParams, seed: int, width: int, height: int) -> None:
        self.seed, self.width, self.height = seed, width, height
        self._n = height * width * 3
        rng = np.random.default_rng([seed, int(_Stream.RGB_POOL)])
        self._pool = rng.standard_normal(self._n + RGB_POOL_SHIFTS, dtype=np.float32)
        levels = np.arange(256, dtype=np.float64)
        sigma = p.gain * np.sqrt(p.read_dn**2 + p.shot_dn * p.exposure * levels)
        self._sigma = sigma.astype(np.float32)  # noise RMS per rendered level [DN]
        self._mean = (p.gain * p.exposure * levels).astype(np.float32)
        self._unit_mean = p.gain * p.exposure == 1.0
        self._mean_u8 = np.clip(np.rint(self._mean), 0, 255).astype(np.uint8)
        self._scaled = np.empty((height, width, 3), np.float32)
        self._level = np.empty((height, width, 3), np.float32)

    @property
    def unit_mean(self) -> bool:
        """Exposure times gain is 1: the mean is the rendered colour."""
        return self._unit_mean

    def mean_of(self, rgb: U8) -> U8:
        """The mean output levels of ``rgb`` (any shape), as 8 bits."""
        return cv2.LUT(rgb, self._mean_u8)

    def apply(self, rgb: U8, index: int, region: Region | None) -> U8:
        rows, cols = _window(region, self.width, self.height)
        src = rgb[rows, cols]
        h, w = src.shape[:2]
        offset = int(
            _rng(self.seed, index, _Stream.RGB).integers(0, RGB_POOL_SHIFTS, endpoint=True)
        )
        noise = self._pool[offset : offset + self._n].reshape(self.height, self.width, 3)
        scaled = self._scaled[:h, :w]
        cv2.LUT(src, self._sigma, dst=scaled)
        cv2.multiply(scaled, noise[rows, cols], dst=scaled)
        out = np.zeros((self.height, self.width, 3), np.uint8)
        if self._unit_mean:
            base: NDArray[np.generic] = src
        else:
            base = self._level[:h, :w]
            cv2.LUT(src, self._mean, dst=base)
        cv2.add(base, scaled, dst=out[rows, cols], dtype=cv2.CV_8U)  # rounds and saturates
        return out


@dataclass(frozen=True, slots=True)
class FrameFate:
    """What happens to frame ``index``.

    Attributes:
        index: frame number k.
        dropped: the frame never arrives.
        delay_frames: how many frame periods later than on time it arrives (0: on time;
            meaningless when dropped).
    """

    index: int
    dropped: bool
    delay_frames: int

    @property
    def arrival_index(self) -> int | None:
        """The frame slot it arrives in (``index + delay_frames``), None if dropped."""
        return None if self.dropped else self.index + self.delay_frames


class FrameTiming:
    """Decides, per frame index, whether the frame is dropped or late, from ``(seed, index)``.

    Args:
        params: the ``[camera_noise]`` parameters (``ideal``: every frame on time).
    """

    def __init__(self, params: CameraNoiseParams) -> None:
        t = params.timing
        self._seed = params.seed
        self._ideal = params.ideal
        self._drop = t.drop_rate
        self._late_cdf = np.cumsum(t.late_probs) if t.late_probs else np.zeros(0)
        self.max_delay_frames = 0 if params.ideal else t.max_delay_frames

    def fate(self, index: int) -> FrameFate:
        """Frame ``index``'s fate (the same whenever and wherever it is asked)."""
        if self._ideal:
            return FrameFate(index, False, 0)
        u_drop, u_late = _rng(self._seed, index, _Stream.TIMING).random(2)
        if u_drop < self._drop:
            return FrameFate(index, True, 0)
        late = int(np.searchsorted(self._late_cdf, u_late, side="right"))
        delay = 0 if late >= self._late_cdf.size else late + 1
        return FrameFate(index, False, delay)

    def arriving(self, slot: int) -> list[int]:
        """Indices of the frames that arrive in frame slot ``slot``, oldest first (a late
        frame can arrive together with a newer one; the consumer keeps what it wants)."""
        first = max(0, slot - self.max_delay_frames)
        return [k for k in range(first, slot + 1) if self.fate(k).arrival_index == slot]
