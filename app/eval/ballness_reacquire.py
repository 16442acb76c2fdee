"""The reacquire threshold: the start threshold of a lost track's colour (beyond the paper).

A first start takes the most confident blob of any colour (the search chooses the colour by
it), so its threshold is calibrated on each image's most confident blob. A lost track restarts
on the colour it was lost on: ODM sees only blobs of that colour, so what may start it falsely
is the most confident blob *of the ball's colour*. The reacquire threshold is the same
calibration (`ballness_train.calibrate`), on the same out-of-fold confidences, with each image's
blobs narrowed to those of its day's ball colour. A day without a ball has no colour to narrow
to: its images are left out.

A blob's colour is the circular mean hue of the saturated, non-background pixels at the centre
of its patch; a day's ball colour is the interval of all its balls' hues, refined as ACD refines
a chosen interval (`refine.refined_interval`).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import replace

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import ImageBlobs
from tracklens.pipelines.ball.acd import AcdConfig, HueInterval
from tracklens.pipelines.ball.acd.hues import HUE_MAX, circular_mean_hue
from tracklens.pipelines.ball.acd.refine import interval_about

CORE_PX = 4.0  # the patch's central disc (the blob's own pixels for any blob of 4 px or more)
MIN_PIXELS = 5  # a blob with fewer saturated pixels there has no colour


def blob_hues(patches: np.ndarray, config: AcdConfig) -> np.ndarray:
    """(N,) the circular mean hue of each (4, S, S) uint8 patch's central saturated pixels that
    are not of the background colours; NaN where there are fewer than MIN_PIXELS."""
    n, _, s, _ = patches.shape
    if n == 0:
        return np.zeros(0)
    bgr = np.ascontiguousarray(patches[:, :3].transpose(0, 2, 3, 1)).reshape(n * s, s, 3)
    hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV).reshape(n, s, s, 3)
    yy, xx = np.mgrid[:s, :s] + 0.5 - s / 2
    core = np.hypot(xx, yy) <= CORE_PX
    coloured = (
        core
        & (hsv[..., 1] >= config.s_min)
        & (hsv[..., 2] >= config.v_min)
        & (patches[:, 3] == 0)  # not a background pixel
    )
    angle = hsv[..., 0].astype(np.float64) * (2.0 * math.pi / HUE_MAX)
    c = np.where(coloured, np.cos(angle), 0.0).sum(axis=(1, 2))
    s_ = np.where(coloured, np.sin(angle), 0.0).sum(axis=(1, 2))
    hue = (np.arctan2(s_, c) % (2.0 * math.pi)) * (HUE_MAX / (2.0 * math.pi))
    return np.where(coloured.sum(axis=(1, 2)) >= MIN_PIXELS, hue, np.nan)


def ball_interval(hues: np.ndarray, config: AcdConfig) -> HueInterval | None:
    """The interval of a day's ball hues, as ACD refines one (`refine.interval_about`, within
    one sweep window of their circular mean). None without a coloured ball."""
    hues = hues[np.isfinite(hues)]
    if hues.size == 0:
        return None
    width, _, _ = config.resolved()
    return interval_about(hues, round(circular_mean_hue(hues)), width, config)


def of_ball_colour(
    images: Sequence[ImageBlobs], confidences: Sequence[np.ndarray], config: AcdConfig
) -> tuple[list[ImageBlobs], list[np.ndarray]]:
    """Each image of a day with a coloured ball, narrowed to its blobs of that day's ball
    colour, with their confidences."""
    hues = [blob_hues(i.patches, config) for i in images]
    balls: dict[str, list[np.ndarray]] = defaultdict(list)
    for image, h in zip(images, hues, strict=True):
        balls[image.group].append(h[image.labels == 1])
    intervals = {g: ball_interval(np.concatenate(h), config) for g, h in balls.items()}
    narrowed, kept = [], []
    for image, h, conf in zip(images, hues, confidences, strict=True):
        interval = intervals[image.group]
        if interval is None:
            continue
        mine = np.array([np.isfinite(x) and interval.contains(round(x)) for x in h], bool)
        narrowed.append(
            replace(
                image,
                patches=image.patches[mine],
                size=image.size[mine],
                labels=image.labels[mine],
                hit=image.hit[mine],
            )
        )
        kept.append(conf[mine])
    return narrowed, kept
