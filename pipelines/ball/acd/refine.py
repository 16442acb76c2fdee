"""The default mode's re-centred interval: the chosen window narrowed to the blob's own hues."""

from __future__ import annotations

import math

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.config import AcdConfig
from tracklens.pipelines.ball.acd.hues import HUE_MAX, HueInterval
from tracklens.pipelines.ball.acd.result import Candidate


def refined_interval(
    hsv: np.ndarray, fg: np.ndarray, chosen: Candidate, config: AcdConfig, scale: float
) -> HueInterval:
    """The chosen window re-centred on, and narrowed to, the quantiles of the blob's own hues.

    The blob was traced in one window, so a ball whose hue sits near that window's edge has
    pixels just outside it: hues up to one window-width from the window's centre count, so the
    refined interval may leave the window to centre on the ball.
    """
    iv = chosen.interval
    width = (iv.hi - iv.lo) % HUE_MAX + 1
    base = iv.lo + width // 2
    pts = np.rint((chosen.contour.astype(np.float64) + 0.5) * scale - 0.5).astype(np.int32)
    x, y, w, h = cv2.boundingRect(pts)
    blob = np.zeros((h, w), np.uint8)
    cv2.drawContours(blob, [pts - np.array([x, y], np.int32)], -1, 255, -1)
    cv2.bitwise_and(blob, fg[y : y + h, x : x + w], dst=blob)
    hues = hsv[y : y + h, x : x + w, 0][blob > 0].astype(np.int32)
    refined = interval_about(hues, base, width, config)
    return iv if refined is None else refined


def interval_about(
    hues: np.ndarray, base: int, width: int, config: AcdConfig
) -> HueInterval | None:
    """The interval of `hues` within `width` of hue `base`: their `refine_quantiles`,
    `refine_margin` either side, between `refine_min_width` and `width` about their median
    hue. None where no hue is that near."""
    rel = (hues - base + HUE_MAX // 2) % HUE_MAX - HUE_MAX // 2  # signed offset from the centre
    rel = rel[np.abs(rel) <= width]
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
