"""The unknown colour: the first moving object, paper 2 section 2.2.2.

Motion: the grayscale frame 0.3 s before is subtracted from this one, a 5x5 median removes
lone pixels, and there is motion when at least 2 % of the pixels changed. The region of
interest is the bounding box of the changed pixels (one mover, as in the paper's results),
grown by a margin. The hue and intensity histograms of that region give the seed colour
(their most frequent values) and the seed pixel is the one whose 8 neighbours best match them;
of several strong colours in it, the one whose grown region is largest (see `learn_colour`).

Departures, and why:
- "Changed" is a difference above `diff_threshold` grey levels, not "different than zero":
  sensor noise makes nearly every pixel of a real difference image non-zero.
- The grayscale is the HSI intensity (R + G + B) / 3, already computed for the region growing.
- Only chromatic pixels (HSV S >= `min_saturation`) enter the hue histogram (grey has no
  hue), and the intensity histogram is taken over the pixels of the modal hue (+- the merge
  window), so the two modes describe one colour, not the hue of the shirt and the intensity of
  the wall behind it. Both histograms are smoothed (a triangular kernel, circular on hue)
  before the mode is taken, so the mode is the centre of the colour's spread, not one lucky bin.
- The paper recomputes the colour "for the region of interest" when the seed is lost; the
  pipeline does that over the last region's box, accepting the new colour only within
  `relearn_max_hue_shift_deg` of the old one (light changes intensity more than hue; a target
  that walked out of view leaves only background in that box), and otherwise waits for the
  next motion.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from tracklens.pipelines.follow.hsi import HUE_STEP_DEG, HUE_UNITS, HsiImage
from tracklens.pipelines.follow.region_growing import ColourModel, GrowConfig, grow_region
from tracklens.pipelines.follow.result import Seed
from tracklens.pipelines.ranges import ranged


@dataclass(frozen=True)
class MotionConfig:
    interval_s: float = ranged(0.3, gt=0)  # the paper's time between the two frames
    # no reference frame this recent: no verdict (a gap in the stream)
    max_interval_s: float = ranged(0.5, gt=0)
    # grey levels a pixel must change by to count as moving
    diff_threshold: int = ranged(12, ge=0, le=255)
    median_ksize: int = ranged(5, ge=0, le=99)  # the paper's 5x5 median
    min_fraction: float = ranged(0.02, ge=0, le=1)  # the paper's 2 % of the pixels
    roi_margin_px: int = 6
    min_saturation: int = ranged(40, ge=0, le=255)  # as GrowConfig.min_saturation
    hue_smooth_deg: float = 6.0  # +- triangle on the hue histogram
    # a hue peak this fraction of the highest is a candidate colour
    mode_share: float = ranged(0.3, ge=0, le=1)
    intensity_smooth: int = 4  # +- triangle on the intensity histogram
    max_buffer: int = ranged(64, gt=0)  # frames kept while waiting for one 0.3 s old


@dataclass(frozen=True)
class MotionResult:
    mask: np.ndarray = field(repr=False)  # bool HxW, changed pixels after the median
    fraction: float  # of the image
    moving: bool
    roi: tuple[int, int, int, int] | None  # x, y, w, h when moving
    reference_stamp_ns: int


@dataclass(frozen=True)
class LearnedColour:
    seed: Seed
    seed_px: tuple[int, int]  # (u, v)
    roi: tuple[int, int, int, int]


class MotionDetector:
    """Feed it one camera's grayscale frames with their stamps; it keeps those it still needs."""

    def __init__(self, config: MotionConfig) -> None:
        self.config = config
        self._frames: deque[tuple[int, np.ndarray]] = deque(maxlen=config.max_buffer)

    def reset(self) -> None:
        """Forget the buffered frames (the camera moved: a difference would be all motion)."""
        self._frames.clear()

    def step(self, stamp_ns: int, gray: np.ndarray) -> MotionResult | None:
        """The motion between this frame and the newest one at least 0.3 s older, or None when
        there is none yet."""
        cfg = self.config
        cutoff = stamp_ns - round(cfg.interval_s * 1e9)
        ref = None
        while self._frames and self._frames[0][0] <= cutoff:
            ref = self._frames.popleft()
        if ref is not None:
            self._frames.appendleft(ref)  # still the best reference for the next frame
        self._frames.append((stamp_ns, gray.copy()))
        if ref is None or stamp_ns - ref[0] > round(cfg.max_interval_s * 1e9):
            return None
        if ref[1].shape != gray.shape:
            self.reset()
            self._frames.append((stamp_ns, gray.copy()))
            return None
        diff = cv2.absdiff(gray, ref[1])
        if cfg.median_ksize > 1:
            diff = cv2.medianBlur(diff, cfg.median_ksize)
        # median(threshold(d)) == threshold(median(d)): the order does not matter.
        # OpenCV's stubs omit compare's scalar form
        changed = cv2.compare(diff, cfg.diff_threshold, cv2.CMP_GT)  # type: ignore[call-overload]
        count = cv2.countNonZero(changed)
        fraction = count / changed.size
        moving = fraction >= cfg.min_fraction
        roi = None
        if moving:
            x, y, w, h = cv2.boundingRect(changed)
            m = cfg.roi_margin_px
            x0, y0 = max(0, x - m), max(0, y - m)
            x1, y1 = min(gray.shape[1], x + w + m), min(gray.shape[0], y + h + m)
            roi = (x0, y0, x1 - x0, y1 - y0)
        return MotionResult(changed > 0, fraction, moving, roi, ref[0])


def _smooth(hist: np.ndarray, half: int, circular: bool) -> np.ndarray:
    if half <= 0:
        return hist
    k = half + 1.0 - np.abs(np.arange(-half, half + 1))  # a triangle: no flat top to tie on
    if circular:
        padded = np.concatenate([hist[-half:], hist, hist[:half]])
        return np.convolve(padded, k, mode="valid")
    return np.convolve(hist, k, mode="same")


def learn_colour(
    hsi: HsiImage, roi: tuple[int, int, int, int], config: MotionConfig, grow: GrowConfig
) -> LearnedColour | None:
    """The seed colour and pixel of the region of interest (None: no chromatic pixel in it).

    The paper takes the most frequent hue. A walking person's region of interest holds two
    colours at least (shirt and trousers), and the legs, which move most, can outnumber the
    shirt there; the paper's closing remark, train on the mover "that occupy greater portion of
    the image", is applied to the colours instead: each strong mode of the hue histogram is
    grown over the whole image, and the colour whose region is largest is learned.
    """
    x, y, w, h = roi
    planes = hsi.planes[y : y + h, x : x + w]
    chromatic = planes[..., 1] >= config.min_saturation
    if not chromatic.any():
        return None
    hue_hist = np.bincount(planes[..., 0][chromatic], minlength=HUE_UNITS)[:HUE_UNITS]
    half_h = round(config.hue_smooth_deg / HUE_STEP_DEG)
    smoothed = _smooth(hue_hist.astype(np.float64), half_h, circular=True)
    best, best_pixels = None, -1
    for mode_unit in _hue_modes(smoothed, grow.hue_tolerance_deg, config.mode_share):
        learned = _colour_at(planes, chromatic, mode_unit, (x, y), config, grow)
        if learned is None:
            continue
        model = ColourModel.around(learned.seed, grow.hue_tolerance_deg, grow.intensity_tolerance)
        region = grow_region(hsi, learned.seed_px, model, grow)
        pixels = 0 if region is None else region.pixels
        if pixels > best_pixels:
            best, best_pixels = replace(learned, roi=roi), pixels
    return best


def _hue_modes(smoothed: np.ndarray, tolerance_deg: float, share: float) -> list[int]:
    """Peaks of the circular hue histogram at least `share` of the highest, strongest first,
    each more than two merge windows from a stronger one (a different colour)."""
    is_peak = (smoothed >= np.roll(smoothed, 1)) & (smoothed > np.roll(smoothed, -1))
    peaks: list[int] = sorted(np.flatnonzero(is_peak).tolist(), key=lambda k: -smoothed[k])
    if not peaks:
        return [int(np.argmax(smoothed))]
    apart = 2.0 * tolerance_deg / HUE_STEP_DEG
    kept: list[int] = []
    for k in peaks:
        if smoothed[k] < share * smoothed[peaks[0]]:
            break
        d = [min(abs(k - j), HUE_UNITS - abs(k - j)) for j in kept]
        if all(dd > apart for dd in d):
            kept.append(k)
    return kept


def _colour_at(
    planes: np.ndarray,
    chromatic: np.ndarray,
    mode_unit: int,
    origin: tuple[int, int],
    config: MotionConfig,
    grow: GrowConfig,
) -> LearnedColour | None:
    """The seed of one hue mode: the intensity mode of that hue's pixels, and the pixel whose
    8 neighbours best match both (the paper's seed criterion)."""
    hue, inten = planes[..., 0], planes[..., 2]
    d = np.abs(hue.astype(np.int16) - mode_unit) % HUE_UNITS
    hue_dist_deg = np.minimum(d, HUE_UNITS - d).astype(np.float32) * HUE_STEP_DEG
    of_hue = chromatic & (hue_dist_deg <= grow.hue_tolerance_deg)
    int_hist = np.bincount(inten[of_hue], minlength=256).astype(np.float64)
    intensity = float(np.argmax(_smooth(int_hist, config.intensity_smooth, circular=False)))
    # Seed pixel: the best mean match over the pixel and its 8 neighbours (a box filter of a
    # per-pixel cost: 0 at the modes, 1 at the edge of the merge window, capped at 2).
    cost = hue_dist_deg / grow.hue_tolerance_deg + np.abs(inten.astype(np.float32) - intensity) / (
        grow.intensity_tolerance
    )
    cost = np.where(chromatic, np.minimum(cost, 2.0), 2.0).astype(np.float32)
    mean_cost = cv2.blur(cost, (3, 3), borderType=cv2.BORDER_REPLICATE)
    k = int(np.argmin(mean_cost))
    if mean_cost.flat[k] > 1.0:
        return None
    v, u = divmod(k, planes.shape[1])
    seed = Seed(mode_unit * HUE_STEP_DEG, intensity)
    return LearnedColour(seed, (origin[0] + u, origin[1] + v), (0, 0, 0, 0))


def hue_shift_deg(a: Seed, b: Seed) -> float:
    d = abs(a.hue_deg - b.hue_deg) % 360.0
    return math.fabs(min(d, 360.0 - d))
