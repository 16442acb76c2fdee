"""The indoor world's palette (albedo BGR, 0..255 at full light) and HSI conversions.

HSI as in paper 2: H in degrees 0..360 (the same as OpenCV's 8-bit HSV hue times 2), I = mean
of R, G and B. Albedos are what a surface reflects; rendered values are albedo times the
shading of the face and the local light (see ``lighting``), times the global drift.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

BGR = tuple[float, float, float]

WALL: BGR = (206.0, 222.0, 230.0)  # cream paint
SKIRTING: BGR = (70.0, 78.0, 88.0)
DOOR: BGR = (60.0, 92.0, 130.0)  # wood
DOOR_FRAME: BGR = (150.0, 152.0, 150.0)
CEILING: BGR = (200.0, 202.0, 201.0)
CEILING_LIGHT: BGR = (250.0, 252.0, 252.0)
FLOOR: BGR = (120.0, 134.0, 146.0)  # beige-grey vinyl tiles

RED_SHIRT: BGR = (40.0, 28.0, 175.0)
BLUE_SHIRT: BGR = (205.0, 120.0, 55.0)
BLUE_JEANS: BGR = (120.0, 72.0, 42.0)
SKIN: BGR = (120.0, 150.0, 200.0)
HAIR: BGR = (30.0, 40.0, 55.0)
SHOES: BGR = (35.0, 35.0, 38.0)

CONE: BGR = (20.0, 85.0, 240.0)  # traffic-cone red-orange
CONE_BAND: BGR = (225.0, 228.0, 228.0)
CONE_BASE: BGR = (30.0, 30.0, 32.0)

WOOD: BGR = (70.0, 110.0, 150.0)
GREY_METAL: BGR = (150.0, 150.0, 145.0)
WHITE_DESK: BGR = (212.0, 214.0, 210.0)
DARK: BGR = (48.0, 46.0, 52.0)
GREEN: BGR = (70.0, 140.0, 60.0)
YELLOW: BGR = (40.0, 190.0, 220.0)
TEAL: BGR = (150.0, 140.0, 40.0)
CARDBOARD: BGR = (95.0, 140.0, 175.0)


def hsi(bgr: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """(hue degrees 0..360, intensity 0..255) of one BGR colour (hue 0 for a grey)."""
    h = _hue_exact(np.asarray(bgr, float))
    return (0.0 if h is None else h), float(np.mean(bgr))


def _hue_exact(bgr: np.ndarray) -> float | None:
    b, g, r = bgr
    mx, mn = max(r, g, b), min(r, g, b)
    if mx - mn < 1e-9:
        return None
    if mx == r:
        h = 60.0 * (g - b) / (mx - mn)
    elif mx == g:
        h = 60.0 * (2.0 + (b - r) / (mx - mn))
    else:
        h = 60.0 * (4.0 + (r - g) / (mx - mn))
    return h % 360.0


def image_hsi(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel (hue degrees as OpenCV hue * 2, intensity) of a BGR uint8 image."""
    h = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)[..., 0].astype(np.float32) * 2.0
    return h, img.astype(np.float32).mean(axis=2)
