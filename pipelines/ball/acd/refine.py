"""The default mode's re-centred interval: the chosen window moved onto the ball's own hues."""

from __future__ import annotations

import math

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.config import AcdConfig
from tracklens.pipelines.ball.acd.hues import HUE_MAX, HueInterval, hue_offsets
from tracklens.pipelines.ball.acd.result import Candidate
from tracklens.pipelines.ball.background import foreground_mask

PEAK_SMOOTHING = 5  # hues: the histogram's box filter before its peak is taken
RING = (1.2, 2.0)  # radii of the blob's circle: round the ball, clear of its own blurred edge
RING_MIN_SHARE = 0.25  # the ring's pixels, against the ball's, that make it a neighbour


def refined_interval(
    hsv: np.ndarray, fg: np.ndarray, chosen: Candidate, config: AcdConfig, scale: float
) -> HueInterval:
    """The chosen window re-centred on the most common hue inside the blob's enclosing circle,
    narrowed to the quantiles of the hues about it, less the hues at its ends that are commoner
    round the circle than in it (`without_surround`).

    The circle, not the blob: the blob was traced in one window, so where the ball's hue sits
    near that window's edge it is the part of the ball inside the window (a shaded rim, a
    crescent with the hand beside it), and its own hues would hold the interval there (ball2
    through one encoding more: a window of 20-39 on a ball of hue 45, refined to 24-43). The
    circle holds the rest of the ball too. Its hues up to one window-width from the window's
    centre count; their peak is the ball's colour, and the interval is taken about it so that
    a neighbour of another hue in the circle (the hand) does not pull it off.
    """
    iv = chosen.interval
    width = (iv.hi - iv.lo) % HUE_MAX + 1
    hues = circle_pixels(hsv, fg, chosen, scale)[:, 0].astype(np.int32)
    peak = hue_peak(hues, iv.lo + width // 2, width)
    refined = None if peak is None else interval_about(hues, peak, width // 2, config, width)
    if refined is None:
        return iv
    ring = circle_pixels(hsv, fg, chosen, scale, RING)[:, 0].astype(np.int32)
    return without_surround(refined, hues, ring, config.refine_min_width)


def without_surround(
    iv: HueInterval, ball: np.ndarray, ring: np.ndarray, min_width: int
) -> HueInterval:
    """`iv` less the hues at either end that are commoner in the `ring` round the ball than on
    the ball itself (each as a share of its own pixels), down to `min_width` hues.

    A ball of nearly the hand's hue (a yellow ball, hue 25, in a hand of 8-16) has its interval
    reach into the hand's hues, and ODM then takes ball and fingers as one blob. Only where
    the ring holds a neighbour (``RING_MIN_SHARE`` of the ball's pixels): a ball alone before
    the background has a few pixels of its own shaded rim there, which must not narrow it."""
    if ring.size < RING_MIN_SHARE * ball.size or ball.size == 0:
        return iv
    width = (iv.hi - iv.lo) % HUE_MAX + 1
    on_ball = _shares(ball, iv.lo, width)
    round_ball = _shares(ring, iv.lo, width)
    lo, hi = 0, width - 1
    while hi - lo + 1 > min_width and round_ball[lo] > on_ball[lo]:
        lo += 1
    while hi - lo + 1 > min_width and round_ball[hi] > on_ball[hi]:
        hi -= 1
    return HueInterval((iv.lo + lo) % HUE_MAX, (iv.lo + hi) % HUE_MAX)


def _shares(hues: np.ndarray, lo: int, width: int) -> np.ndarray:
    """The share of `hues` at each hue of the interval starting at `lo`, `width` long."""
    rel = (hues - lo) % HUE_MAX
    return np.bincount(rel[rel < width], minlength=width)[:width] / hues.size


def ball_s_floor(
    hsv: np.ndarray,
    chosen: Candidate,
    interval: HueInterval,
    floor: int,
    config: AcdConfig,
    scale: float,
) -> int:
    """The S floor a pale ball's colour is tracked at in a grey scene (whose floor is `floor`,
    `masks.saturation_floor`): the `ball_s_quantile` of the S of its pixels (those of
    `interval` in the chosen blob's circle, S down to `floor`), at most ``s_min``.

    ODM follows the ball frame by frame into dark, noisy corners. At the grey scene's floor (30)
    specks of the ball's hue took it on ball2 washed out and darkened (831 -> 772 frames within
    one radius); at s_min it tracked the lit fragments of the pale ball (541 of 831 the ball's
    size), also where the search had found one of them at s_min. The S is read on the search's
    blurred, downscaled frame, which ODM does not blur: blurring narrows S about its mean, so the
    quantile sits a little above the one ODM's pixels have."""
    fg = foreground_mask(hsv, config.background, floor, config.v_min, config.s_max, config.v_max)
    pixels = circle_pixels(hsv, fg, chosen, scale)
    s = pixels[interval.contains_array(pixels[:, 0]), 1]
    if s.size == 0:
        return config.s_min
    return int(np.clip(np.quantile(s, config.ball_s_quantile), floor, config.s_min))


def circle_pixels(
    hsv: np.ndarray,
    fg: np.ndarray,
    chosen: Candidate,
    scale: float,
    ring: tuple[float, float] | None = None,
) -> np.ndarray:
    """(N, 3) HSV of the foreground pixels inside the chosen blob's enclosing circle, or in the
    `ring` between two multiples of its radius."""
    (u, v), r = chosen.centre, chosen.radius
    inner, outer = (0.0, 1.0) if ring is None else ring
    cx, cy, cr = (u + 0.5) * scale - 0.5, (v + 0.5) * scale - 0.5, r * scale * outer
    h, w = fg.shape
    x0, x1 = max(0, math.floor(cx - cr)), min(w, math.ceil(cx + cr) + 1)
    y0, y1 = max(0, math.floor(cy - cr)), min(h, math.ceil(cy + cr) + 1)
    disc = np.zeros((y1 - y0, x1 - x0), np.uint8)
    centre = (round(cx - x0), round(cy - y0))
    cv2.circle(disc, centre, max(1, round(cr)), 255, -1)
    if inner > 0.0:
        cv2.circle(disc, centre, max(1, round(r * scale * inner)), 0, -1)
    cv2.bitwise_and(disc, fg[y0:y1, x0:x1], dst=disc)
    return hsv[y0:y1, x0:x1][disc > 0]


def hue_peak(hues: np.ndarray, base: int, reach: int) -> int | None:
    """The most common of `hues` within `reach` of hue `base`: the peak of their histogram
    smoothed over `PEAK_SMOOTHING` hues, then the median of the hues that near it (the box
    filter moves a peak towards its heavier side). None where no hue is within `reach`."""
    rel = hue_offsets(hues, base)
    rel = rel[np.abs(rel) <= reach]
    if rel.size == 0:
        return None
    counts = np.bincount(rel + reach, minlength=2 * reach + 1).astype(np.float64)
    smoothed = np.convolve(counts, np.ones(PEAK_SMOOTHING), mode="same")
    peak = int(np.argmax(smoothed)) - reach
    near = rel[np.abs(rel - peak) <= PEAK_SMOOTHING // 2]
    return (base + round(float(np.median(near)))) % HUE_MAX


def interval_about(
    hues: np.ndarray, base: int, reach: int, config: AcdConfig, width: int | None = None
) -> HueInterval | None:
    """The interval of `hues` within `reach` of hue `base`: their `refine_quantiles`,
    `refine_margin` either side, between `refine_min_width` and `width` (default `reach`)
    about their median hue. None where no hue is that near."""
    width = reach if width is None else width
    rel = hue_offsets(hues, base)
    rel = rel[np.abs(rel) <= reach]
    if rel.size == 0:
        return None
    q_lo, q_hi = np.quantile(rel, config.refine_quantiles)
    lo = math.floor(q_lo) - config.refine_margin
    hi = math.ceil(q_hi) + config.refine_margin
    target = min(max(hi - lo + 1, config.refine_min_width), width)
    if target != hi - lo + 1:
        lo = round(float(np.median(rel)) - (target - 1) / 2)
        hi = lo + target - 1
    return HueInterval((base + lo) % HUE_MAX, (base + hi) % HUE_MAX)
