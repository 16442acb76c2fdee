"""Named background colours: the known dominant ground colours paper 1 removes before its sweep.

Each name maps to one or more inclusive HSV boxes in OpenCV's 8-bit HSV (H 0..179, S and V
0..255); a box with h_lo > h_hi wraps through 180. The boxes are deliberately narrow in hue:
on the RoboCup images (``/work/shared/data``) the field sits at H 50-64 while the yellow/orange
ball's median hue is 28-44, so "green" must not reach down into the yellows.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class HsvBox:
    """Inclusive HSV bounds; h_lo > h_hi wraps through 180."""

    h_lo: int
    h_hi: int
    s_lo: int = 0
    s_hi: int = 255
    v_lo: int = 0
    v_hi: int = 255

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        """uint8 0/255 mask of the pixels inside the box."""
        lo_s, hi_s, lo_v, hi_v = self.s_lo, self.s_hi, self.v_lo, self.v_hi
        if self.h_lo <= self.h_hi:
            return cv2.inRange(hsv, (self.h_lo, lo_s, lo_v), (self.h_hi, hi_s, hi_v))
        a = cv2.inRange(hsv, (self.h_lo, lo_s, lo_v), (179, hi_s, hi_v))
        b = cv2.inRange(hsv, (0, lo_s, lo_v), (self.h_hi, hi_s, hi_v))
        return cv2.bitwise_or(a, b)


# The field: hue 45..85 at any useful saturation (greys are removed by the sweep's S bound).
# White: low saturation and bright (lines, walls). Black: dark (robots, tyres); not removed
# unless asked for, since the sweep's V bound already drops the darkest pixels.
BACKGROUND_COLOURS: dict[str, tuple[HsvBox, ...]] = {
    "green": (HsvBox(45, 85, s_lo=40),),
    "white": (HsvBox(0, 179, s_hi=50, v_lo=120),),
    "black": (HsvBox(0, 179, v_hi=45),),
}


def boxes_for(names: Iterable[str]) -> tuple[HsvBox, ...]:
    """The HSV boxes of the named colours; KeyError names the unknown colour."""
    out: list[HsvBox] = []
    for name in names:
        try:
            out.extend(BACKGROUND_COLOURS[name])
        except KeyError:
            known = ", ".join(sorted(BACKGROUND_COLOURS))
            raise KeyError(f"unknown background colour {name!r} (known: {known})") from None
    return tuple(out)


def background_mask(hsv: np.ndarray, names: Iterable[str]) -> np.ndarray:
    """uint8 0/255 mask of the pixels of any of the named background colours."""
    mask = np.zeros(hsv.shape[:2], np.uint8)
    for box in boxes_for(names):
        cv2.bitwise_or(mask, box.mask(hsv), dst=mask)
    return mask


def foreground_mask(
    hsv: np.ndarray,
    names: Iterable[str],
    s_min: int = 0,
    v_min: int = 0,
    s_max: int = 255,
    v_max: int = 255,
) -> np.ndarray:
    """uint8 0/255: pixels within the S/V bounds and of none of the named background colours."""
    fg = cv2.inRange(hsv, (0, s_min, v_min), (179, s_max, v_max))
    for box in boxes_for(names):
        # Only a box that can overlap the S/V bounds needs a pass.
        if box.s_hi < s_min or box.s_lo > s_max or box.v_hi < v_min or box.v_lo > v_max:
            continue
        cv2.bitwise_and(fg, cv2.bitwise_not(box.mask(hsv)), dst=fg)
    return fg


def remove_background(image_hsv: np.ndarray, names: Iterable[str]) -> np.ndarray:
    """A copy of the HSV image with the background pixels set to zero (for views and tests)."""
    out = image_hsv.copy()
    out[background_mask(image_hsv, names) > 0] = 0
    return out
