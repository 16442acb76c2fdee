"""The one pass over the frame both modes share, and each hue window's mask from it.

Blur, one HSV conversion, one foreground mask (the named background colours removed), the hue
quantised once through a lookup table; each hue window's mask is then a second lookup on that
quantised image, and the histogram of the quantised image tells which windows have too few
pixels to hold a blob.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.config import AcdConfig
from tracklens.pipelines.ball.acd.hues import HUE_MAX, HueInterval, hue_windows
from tracklens.pipelines.ball.background import foreground_mask


@dataclass(frozen=True)
class WindowTables:
    """Lookup tables of one (window, step): hue -> bin, and per window bin -> 255 if inside."""

    intervals: tuple[HueInterval, ...]
    hue_lut: np.ndarray  # 256 -> bin index (255 for hues above 179)
    window_luts: tuple[np.ndarray, ...]
    window_bins: tuple[np.ndarray, ...]


_TABLES: dict[tuple[int, int], WindowTables] = {}


def window_tables(width: int, step: int) -> WindowTables:
    """The (cached) tables of the windows of `width` hues every `step`."""
    key = (width, step)
    if key not in _TABLES:
        quantum = math.gcd(width, step)
        n_bins = HUE_MAX // quantum
        hue_lut = np.full(256, 255, np.uint8)
        hue_lut[:HUE_MAX] = np.arange(HUE_MAX) // quantum
        intervals = hue_windows(width, step)
        luts, bins = [], []
        for iv in intervals:
            b = (np.arange(width // quantum) + iv.lo // quantum) % n_bins
            lut = np.zeros(256, np.uint8)
            lut[b] = 255
            luts.append(lut)
            bins.append(b)
        _TABLES[key] = WindowTables(intervals, hue_lut, tuple(luts), tuple(bins))
    return _TABLES[key]


def blurred_hsv(image_bgr: np.ndarray, blur_ksize: int, scale: float = 1.0) -> np.ndarray:
    """The paper's "blurred to remove noise" then HSV; downscaled by area averaging first."""
    return blurred(image_bgr, blur_ksize, scale)[1]


def blurred(image_bgr: np.ndarray, blur_ksize: int, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(blurred work-scale BGR, its HSV)."""
    img = image_bgr
    k = blur_ksize
    if scale != 1.0:
        h, w = image_bgr.shape[:2]
        size = (max(1, round(w * scale)), max(1, round(h * scale)))
        img = cv2.resize(image_bgr, size, interpolation=cv2.INTER_AREA)
        k = max(1, round(blur_ksize * scale)) | 1
    if k > 1:
        img = cv2.GaussianBlur(img, (k, k), 0)
    return img, cv2.cvtColor(img, cv2.COLOR_BGR2HSV)


@dataclass(frozen=True)
class WorkFrame:
    """The frame at the sweep's scale, ready for the windows' masks."""

    bgr: np.ndarray  # blurred BGR
    hsv: np.ndarray  # its HSV
    foreground: np.ndarray  # uint8 255 where the background removal kept the pixel
    bins: np.ndarray  # uint8 hue bin of each foreground pixel, 255 on the background
    hist: np.ndarray  # pixels per bin value (256)


def work_frame(
    image_bgr: np.ndarray, config: AcdConfig, tables: WindowTables, scale: float
) -> WorkFrame:
    """Blur, HSV, foreground (opened in default mode if asked) and quantised hues, once."""
    bgr, hsv = blurred(image_bgr, config.blur_ksize, scale)
    fg = foreground_mask(
        hsv, config.background, config.s_min, config.v_min, config.s_max, config.v_max
    )
    k_open = max(1, round(config.open_ksize * scale)) if config.open_ksize > 0 else 0
    if config.mode != "literal" and k_open > 1:  # speckle makes most contours: remove it once
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k_open, k_open))
        fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, kernel)
    bins = cv2.LUT(cv2.extractChannel(hsv, 0), tables.hue_lut)
    cv2.bitwise_or(bins, cv2.bitwise_not(fg), dst=bins)  # background -> bin 255
    hist = cv2.calcHist([bins], [0], None, [256], [0, 256]).ravel()
    return WorkFrame(bgr, hsv, fg, bins, hist)
