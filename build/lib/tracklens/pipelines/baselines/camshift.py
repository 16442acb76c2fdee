"""A tracking baseline: OpenCV's CamShift on the back-projection of a hue histogram.

The histogram is learned once from a window round the ball in the first frame (given to it:
this baseline does not find the colour itself), with the same S and V bounds as the ACD; each
frame CamShift moves and resizes the window to the back-projection's mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

Window = tuple[int, int, int, int]  # x, y, w, h px


@dataclass(frozen=True)
class CamShiftConfig:
    bins: int = 30  # hue histogram bins over OpenCV's 0..179
    s_min: int = 60  # pixels below these S, V bounds carry no hue (as the ACD's)
    v_min: int = 50
    max_iterations: int = 10
    epsilon_px: float = 1.0
    min_mass: float = 1.0  # back-projection sum under which the target is lost (0..255 a pixel)


@dataclass(frozen=True)
class CamShiftResult:
    u: float  # centre of the rotated box, px
    v: float
    window: Window


class CamShiftTracker:
    def __init__(self, image_bgr: np.ndarray, window: Window, config: CamShiftConfig) -> None:
        x, y, w, h = window
        if w <= 0 or h <= 0:
            raise ValueError(f"CamShift window must have a positive size, got {window}")
        self.config = config
        hsv = cv2.cvtColor(image_bgr[y : y + h, x : x + w], cv2.COLOR_BGR2HSV)
        mask = self._mask(hsv)
        hist = cv2.calcHist([hsv], [0], mask, [config.bins], [0, 180])
        self.hist = cv2.normalize(hist, hist, 0, 255, cv2.NORM_MINMAX)
        self.window: Window = window
        self._criteria = (
            cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT,
            config.max_iterations,
            config.epsilon_px,
        )

    def _mask(self, hsv: np.ndarray) -> np.ndarray:
        return cv2.inRange(hsv, (0, self.config.s_min, self.config.v_min), (180, 255, 255))

    def step(self, image_bgr: np.ndarray) -> CamShiftResult | None:
        """Move the window on this frame; None when the window holds none of the colour."""
        hsv = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HSV)
        back = cv2.calcBackProject([hsv], [0], self.hist, [0, 180], 1)
        cv2.bitwise_and(back, self._mask(hsv), dst=back)
        x, y, w, h = self.window
        if float(back[y : y + h, x : x + w].sum()) < self.config.min_mass:
            return None
        box, window = cv2.CamShift(back, self.window, self._criteria)
        if window[2] <= 0 or window[3] <= 0:
            return None
        self.window = tuple(int(a) for a in window)  # type: ignore[assignment]
        (u, v), _, _ = box
        return CamShiftResult(float(u), float(v), self.window)
