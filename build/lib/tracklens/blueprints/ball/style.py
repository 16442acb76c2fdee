"""How the ball views look: colours, mask classes, draw order, sizes, the ACD chart's geometry."""

from __future__ import annotations

import math

import numpy as np
from tracklens.blueprints.ball.paths import (
    CAMERA_TRUTH,
    CHOSEN,
    CONTOURS,
    DETECTION,
    ENCLOSING,
    IMAGE,
    MASK,
)
from tracklens.pipelines.ball.acd import HUE_MAX, HueInterval

N_SIGMA = 2.0
# Probability mass inside the n-sigma ellipse of a 2D Gaussian: 1 - exp(-n^2 / 2).
N_SIGMA_MASS = 1.0 - math.exp(-(N_SIGMA**2) / 2.0)

# Mask classes (the SegmentationImage's values).
CLASS_BACKGROUND = 0
CLASS_FOREGROUND = 1
CLASS_BALL = 2

# Colours.
MEASUREMENT_RGB = (255, 140, 0)
TRACK_RGB = (40, 120, 255)
COASTING_RGB = (130, 150, 190)
TRUTH_RGB = (0, 200, 80)
CHOSEN_RGB = (255, 230, 0)
DETECTION_RGB = (255, 255, 255)  # white: readable on a ball of any hue
ROBOT_RGB = (220, 220, 220)
GRID_RGB = (90, 90, 90)
FOOTPRINT_RGB = (120, 120, 160)
BOUND_RGB = (150, 150, 150)
MODEL_RGB = {"cv": TRACK_RGB, "manoeuvre": (230, 60, 200)}  # the IMM's models, by name

# Draw order in the camera view (higher is on top).
DRAW_ORDER = {IMAGE: 0.0, MASK: 1.0, CONTOURS: 2.0, ENCLOSING: 3.0, CHOSEN: 4.0, DETECTION: 5.0}
DRAW_ORDER[CAMERA_TRUTH] = 6.0

# ACD sweep chart: hue on x (0..180), bar height ACD_BAR_SCALE / (1 + score) drawn upwards.
ACD_BAR_SCALE = 100.0
ACD_GRID_SCORES = (0.0, 0.1, 0.5, 1.0)

BALL_RADIUS_M = 0.11  # the 3-D view's ball where the run gives none (the pipeline's default)

# Top-down view: metres drawn in Spatial2DView coordinates (sx = -y, sy = -x).
TOPDOWN_RANGE_M = 6.0
ROBOT_HALF_LENGTH_M = 0.25
ROBOT_HALF_WIDTH_M = 0.22


def interval_width(iv: HueInterval) -> float:
    return float((iv.hi - iv.lo) % HUE_MAX + 1)


def acd_bar_height(score: float) -> float:
    """Bar height in the ACD sweep chart for a score (lower is better): scale / (1 + score)."""
    return ACD_BAR_SCALE / (1.0 + max(float(score), 0.0))


def acd_bars(intervals: list[HueInterval], scores: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Boxes2D centres and half sizes of the sweep's bars (drawn upwards: y is down on screen)."""
    half_w = np.array([interval_width(iv) / 2.0 for iv in intervals])
    x = np.array([iv.lo for iv in intervals], dtype=np.float64) + half_w - 0.5
    h = np.array([acd_bar_height(sc) for sc in scores])
    return np.column_stack([x, -h / 2.0]), np.column_stack([half_w, h / 2.0])
