"""Spherical object detection (ODM), paper 1 section III-B.

Every frame is thresholded on the hue interval the ACD found (with the ACD's S and V bounds and
the named background colours removed where they overlap that interval), noise is removed by a
morphological opening (no blur by default: `OdmConfig.blur_ksize`), and the position is a
centroid from the image's spatial moments, x-bar = m10 / m00, y-bar = m01 / m00. The 0/1 mask is
made by one threshold (no copy when the whole frame was processed).

- ``"literal"``: the paper: the centroid of *all* white pixels. Any other blob of that hue pulls
  it off the ball.
- ``"default"``: the centroid of one blob: the one that best fits a ball (the ACD's roundness
  with its evidence prior, see `pipelines.ball.acd.blob_roundness`), times a Gaussian factor on
  its distance to `predicted_px` when a prediction is given. With a prediction only a window
  around it is processed (blur, HSV and all), falling back to the whole frame when the window
  holds nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from tracklens.pipelines.ball.acd import HUE_MAX, HueInterval, blob_roundness
from tracklens.pipelines.ball.background import boxes_for


@dataclass(frozen=True)
class Detection:
    u: float  # centroid, px (the paper's x-bar = m10 / m00)
    v: float  # centroid, px (y-bar = m01 / m00)
    radius_px: float  # minimum enclosing circle radius of the detected blob
    area_px: float  # m00 of the detected blob
    contour: np.ndarray = field(repr=False)  # (N, 2) int32 outline of the detected blob
    confidence: float | None = None  # the learned scorer's P(ball), where the pipeline asked it


@dataclass(frozen=True)
class OdmResult:
    mask: np.ndarray = field(repr=False)  # uint8 0/1, the hue-thresholded, denoised image
    detection: Detection | None


@dataclass(frozen=True)
class OdmConfig:
    mode: str = "default"  # "default" (best ball-like blob) or "literal" (all pixels, the paper)
    s_min: int = 60  # S and V bounds: keep them equal to the AcdConfig's
    v_min: int = 50
    s_max: int = 255
    v_max: int = 255
    blur_ksize: int = 1  # a box blur before HSV (1: none). Off by default: the opening is the
    # paper's noise removal, a 3x3 blur cost 0.15 ms of a 640x480 frame and changed neither the
    # simulator centroids (< 1 px) nor ball2's (24/24, errors within 0.3 px)
    open_ksize: int = 3  # the paper's "removing noise": an elliptical opening (0: none)
    min_area_px: float = 12.0  # default mode: smaller blobs are ignored
    evidence_area_px: float = 50.0  # roundness prior, as in AcdConfig
    prior_roundness: float = 0.4
    roi_half_px: int = 96  # with predicted_px: process only this square around it (0: never)
    roi_fallback: bool = True  # nothing found in the window: search the whole frame
    distance_sigma_px: float = 48.0  # default mode: Gaussian weight on the distance to predicted_px


def hue_mask(hsv: np.ndarray, interval: HueInterval, config: OdmConfig) -> np.ndarray:
    """uint8 0/255: pixels in the hue interval (wrapping through 180) and the S/V bounds."""
    lo_sv, hi_sv = (config.s_min, config.v_min), (config.s_max, config.v_max)
    if interval.lo <= interval.hi:
        return cv2.inRange(hsv, (interval.lo, *lo_sv), (interval.hi, *hi_sv))
    a = cv2.inRange(hsv, (interval.lo, *lo_sv), (HUE_MAX - 1, *hi_sv))
    return cv2.bitwise_or(a, cv2.inRange(hsv, (0, *lo_sv), (interval.hi, *hi_sv)))


def _hues_overlap(a_lo: int, a_hi: int, b_lo: int, b_hi: int) -> bool:
    def hues(lo: int, hi: int) -> set[int]:
        return set(range(lo, hi + 1)) if lo <= hi else set(range(lo, HUE_MAX)) | set(range(hi + 1))

    return bool(hues(a_lo, a_hi) & hues(b_lo, b_hi))


def _remove_background(
    mask: np.ndarray,
    hsv: np.ndarray,
    interval: HueInterval,
    config: OdmConfig,
    names: tuple[str, ...],
) -> None:
    for box in boxes_for(names):
        if box.s_hi < config.s_min or box.s_lo > config.s_max:
            continue
        if box.v_hi < config.v_min or box.v_lo > config.v_max:
            continue
        if not _hues_overlap(box.h_lo, box.h_hi, interval.lo, interval.hi):
            continue
        cv2.bitwise_and(mask, cv2.bitwise_not(box.mask(hsv)), dst=mask)


def detect_ball(
    image_bgr: np.ndarray,
    interval: HueInterval,
    config: OdmConfig,
    *,
    background: tuple[str, ...] = ("green", "white"),
    predicted_px: tuple[float, float] | None = None,
) -> OdmResult:
    """Threshold on `interval`, denoise, and measure the ball's moment centroid."""
    if config.mode not in ("default", "literal"):
        raise ValueError(f"unknown ODM mode {config.mode!r} (default or literal)")
    h, w = image_bgr.shape[:2]
    if predicted_px is not None and config.roi_half_px > 0:
        u, v = predicted_px
        if math.isfinite(u) and math.isfinite(v):
            r = config.roi_half_px
            x0, y0 = max(0, int(u) - r), max(0, int(v) - r)
            x1, y1 = min(w, int(u) + r + 1), min(h, int(v) + r + 1)
            if x0 < x1 and y0 < y1:
                result = _detect(
                    image_bgr, interval, config, background, predicted_px, (x0, y0, x1, y1)
                )
                if result.detection is not None or not config.roi_fallback:
                    return result
    return _detect(image_bgr, interval, config, background, predicted_px, (0, 0, w, h))


def _detect(
    image_bgr: np.ndarray,
    interval: HueInterval,
    config: OdmConfig,
    background: tuple[str, ...],
    predicted_px: tuple[float, float] | None,
    roi: tuple[int, int, int, int],
) -> OdmResult:
    h, w = image_bgr.shape[:2]
    x0, y0, x1, y1 = roi
    # Blur a slightly larger window so the blur at its edges sees real pixels.
    m = config.blur_ksize // 2
    bx0, by0, bx1, by1 = max(0, x0 - m), max(0, y0 - m), min(w, x1 + m), min(h, y1 + m)
    crop = image_bgr[by0:by1, bx0:bx1]
    if config.blur_ksize > 1:
        crop = cv2.blur(crop, (config.blur_ksize, config.blur_ksize))
    hsv = cv2.cvtColor(crop, cv2.COLOR_BGR2HSV)
    hsv = hsv[y0 - by0 : y1 - by0, x0 - bx0 : x1 - bx0]
    mask = hue_mask(hsv, interval, config)
    _remove_background(mask, hsv, interval, config, background)
    if config.open_ksize > 1:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (config.open_ksize,) * 2)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    if config.mode == "literal":
        detection = _all_pixels(mask, x0, y0)
    else:
        pred = None if predicted_px is None else (predicted_px[0] - x0, predicted_px[1] - y0)
        detection = _best_blob(mask, config, pred, x0, y0)
    mask01 = cv2.threshold(mask, 0, 1, cv2.THRESH_BINARY)[1]  # (np.minimum cost 0.2 ms here)
    if (x0, y0, x1, y1) == (0, 0, w, h):
        return OdmResult(mask=mask01, detection=detection)
    full = np.zeros((h, w), np.uint8)
    full[y0:y1, x0:x1] = mask01
    return OdmResult(mask=full, detection=detection)


def _all_pixels(mask: np.ndarray, x0: int, y0: int) -> Detection | None:
    """The paper: the centroid (x-bar, y-bar) = (m10 / m00, m01 / m00) of every white pixel."""
    mo = cv2.moments(mask, binaryImage=True)
    if mo["m00"] <= 0:
        return None
    pts = cv2.findNonZero(mask)
    (_, _), r = cv2.minEnclosingCircle(pts)
    hull = cv2.convexHull(pts).reshape(-1, 2) + np.array([x0, y0], np.int32)
    return Detection(
        u=x0 + mo["m10"] / mo["m00"],
        v=y0 + mo["m01"] / mo["m00"],
        radius_px=r + 0.5,
        area_px=mo["m00"],
        contour=hull.astype(np.int32),
    )


def _best_blob(
    mask: np.ndarray,
    config: OdmConfig,
    pred: tuple[float, float] | None,
    x0: int,
    y0: int,
) -> Detection | None:
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return None
    hier = hierarchy[0]
    holes: dict[int, list[np.ndarray]] = {}
    for k, hh in enumerate(hier):
        if hh[3] >= 0:
            holes.setdefault(int(hh[3]), []).append(contours[k])
    a0, q0 = config.evidence_area_px, config.prior_roundness
    best, best_fit, best_r = None, -1.0, 0.0
    for k, c in enumerate(contours):
        if hier[k][3] >= 0:
            continue
        pix, fill, solidity, (x, y), r = blob_roundness(c, holes.get(k, ()))
        if pix < config.min_area_px:
            continue
        fit = (pix * fill * solidity + a0 * q0) / (pix + a0)
        if pred is not None:
            d2 = (x - pred[0]) ** 2 + (y - pred[1]) ** 2
            fit *= math.exp(-0.5 * d2 / config.distance_sigma_px**2)
        if fit > best_fit:
            best, best_fit, best_r = c, fit, r
    if best is None:
        return None
    bx, by, bw, bh = cv2.boundingRect(best)
    blob = np.zeros((bh, bw), np.uint8)
    cv2.drawContours(blob, [best - np.array([bx, by], np.int32)], -1, 255, -1)
    cv2.bitwise_and(blob, mask[by : by + bh, bx : bx + bw], dst=blob)
    mo = cv2.moments(blob, binaryImage=True)
    if mo["m00"] <= 0:
        return None
    return Detection(
        u=x0 + bx + mo["m10"] / mo["m00"],
        v=y0 + by + mo["m01"] / mo["m00"],
        radius_px=best_r + 0.5,
        area_px=mo["m00"],
        contour=(best.reshape(-1, 2) + np.array([x0, y0], np.int32)).astype(np.int32),
    )
