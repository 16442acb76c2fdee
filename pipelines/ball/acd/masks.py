"""The one pass over the frame both modes share, and each hue window's mask from it.

Blur, one HSV conversion, one foreground mask (the named background colours removed), the hue
quantised once through a lookup table; each hue window's mask is then a second lookup on that
quantised image, and the histogram of the quantised image tells which windows have too few
pixels to hold a blob.

The paper's S floor is a constant, and on a camera that washes colours out, or with a pale ball
in a drab room, it cuts the ball into fragments or hides it: ball2 with its saturation scaled by
0.45 has the ball at a median S of 50, and the sweep found it whole on 8 of 84 frames at S 60.
Where the default mode finds no ball at the constant, it sweeps again with the floor brought
down to the grey scene's (`saturation_floor`): three times the frame's median S. The hand-held
videos' rooms have a median S of 9-16, the RoboCup halls (a green carpet) 23-128, so there the
floor stays at 60 on every image and no second sweep is made.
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
    s_floor: int  # the S floor the foreground was cut at
    grey_floor: int  # default mode: the frame's grey-scene floor (`saturation_floor`); else s_min


def saturation_floor(saturation: np.ndarray, config: AcdConfig) -> int:
    """The grey scene's S floor of one frame: ``grey_scene_factor`` times its median S, between
    ``s_min_grey`` and ``s_min`` (a colourful scene's floor is the constant). A grey scene's
    pixels are S noise about their median; a ball, however pale, stands out of it."""
    hist = cv2.calcHist([saturation], [0], None, [256], [0, 256]).ravel()
    median = int(np.searchsorted(np.cumsum(hist), 0.5 * saturation.size))
    floor = math.ceil(config.grey_scene_factor * median)
    return max(min(config.s_min_grey, config.s_min), min(config.s_min, floor))


def work_frame(
    image_bgr: np.ndarray,
    config: AcdConfig,
    tables: WindowTables,
    scale: float,
    s_floor: int | None = None,
) -> WorkFrame:
    """Blur, HSV, foreground (at S `s_floor`, default ``s_min``; opened in default mode if
    asked) and quantised hues, once."""
    bgr, hsv = blurred(image_bgr, config.blur_ksize, scale)
    s_floor = config.s_min if s_floor is None else s_floor
    default = config.mode == "default"
    grey_floor = saturation_floor(cv2.extractChannel(hsv, 1), config) if default else config.s_min
    fg = foreground_mask(hsv, config.background, s_floor, config.v_min, config.s_max, config.v_max)
    k_open = max(1, round(config.open_ksize * scale)) if config.open_ksize > 0 else 0
    if config.mode != "literal" and k_open > 1:  # speckle makes most contours: remove it once
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k_open, k_open))
        fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, kernel)
    bins = cv2.LUT(cv2.extractChannel(hsv, 0), tables.hue_lut)
    cv2.bitwise_or(bins, cv2.bitwise_not(fg), dst=bins)  # background -> bin 255
    hist = cv2.calcHist([bins], [0], None, [256], [0, 256]).ravel()
    return WorkFrame(bgr, hsv, fg, bins, hist, s_floor, grey_floor)
