"""The paper's selection rule (literal mode): the contour least unlike its enclosing circle.

Per hue window: external contours, those under ``min_area_px`` dropped as noise, then the
relative error between the area of each one's minimum enclosing circle and its own area; the
least relative error over the whole sweep wins (paper 1, section III-A and its figure 1).
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.hues import HueInterval
from tracklens.pipelines.ball.acd.result import Candidate


def relative_error(radius: float, area: float) -> float:
    """The paper's relative error ``|pi r^2 - A| / A`` of a contour of area A whose minimum
    enclosing circle has radius r: zero for a perfect disk."""
    return abs(math.pi * radius * radius - area) / area


def literal_candidates(
    mask: np.ndarray, iv: HueInterval, min_area: float, scale: float
) -> list[Candidate]:
    """The paper: external contours, small ones dropped, scored by their relative error."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out = []
    s2 = scale * scale
    for c in contours:
        area = cv2.contourArea(c) / s2
        if area < min_area or area <= 0.0:
            continue
        (x, y), r = cv2.minEnclosingCircle(c)
        x, y, r = (x + 0.5) / scale - 0.5, (y + 0.5) / scale - 0.5, r / scale
        rel = relative_error(r, area)
        out.append(Candidate(iv, c.reshape(-1, 2), (x, y), r, area, rel, rel))
    return out
