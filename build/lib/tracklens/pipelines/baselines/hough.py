"""A colour-blind baseline: OpenCV's Hough circle transform on the grey image.

The strongest circle (the first HoughCircles returns) is the detection; no colour, no prior.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Circle:
    u: float  # centre, px
    v: float
    radius_px: float


@dataclass(frozen=True)
class HoughConfig:
    median_ksize: int = 5  # median blur before the transform (OpenCV's advice against noise)
    dp: float = 1.5  # accumulator resolution: image / dp
    min_dist_px: float = 20.0
    canny_high: float = 120.0  # param1: the upper Canny threshold
    accumulator: float = 30.0  # param2: votes a centre needs (fewer: more false circles)
    min_radius_px: int = 3
    max_radius_px: int = 80


def detect_circle(image_bgr: np.ndarray, config: HoughConfig) -> Circle | None:
    """The strongest circle in the frame, or None."""
    grey = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
    if config.median_ksize > 1:
        grey = cv2.medianBlur(grey, config.median_ksize)
    circles = cv2.HoughCircles(
        grey,
        cv2.HOUGH_GRADIENT,
        dp=config.dp,
        minDist=config.min_dist_px,
        param1=config.canny_high,
        param2=config.accumulator,
        minRadius=config.min_radius_px,
        maxRadius=config.max_radius_px,
    )
    if circles is None:
        return None
    u, v, r = (float(x) for x in circles[0, 0])
    return Circle(u, v, r)
