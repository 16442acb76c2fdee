"""Pure metrics of the evaluation: arrays and numbers in, numbers out (no I/O, no simulator).

Each function is tested on hand-made tracks against hand-made truth (tests/test_eval_metrics.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

Box = tuple[float, float, float, float]  # x0, y0, x1, y1 px


def longest_stretch(ok: Sequence[bool], max_gap: int = 5) -> tuple[int, int] | None:
    """First and last index of the longest run of True, gaps of up to `max_gap` False bridged."""
    idx = np.flatnonzero(np.asarray(ok, bool))
    if idx.size == 0:
        return None
    breaks = np.flatnonzero(np.diff(idx) > max_gap + 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    best = int(np.argmax(ends - starts))
    return int(starts[best]), int(ends[best])


def tracked_within(
    estimate_xy: np.ndarray, truth_xy: np.ndarray, rel: float = 0.1, floor_m: float = 0.1
) -> np.ndarray:
    """Per frame: the estimate (N, 2; nan where there is none) lies within `rel` of the true
    distance (at least `floor_m`) of the truth (N, 2)."""
    error = np.hypot(*(np.asarray(estimate_xy) - np.asarray(truth_xy)).T)
    limit = np.maximum(floor_m, rel * np.hypot(*np.asarray(truth_xy).T))
    return np.nan_to_num(error, nan=np.inf) <= limit


@dataclass(frozen=True)
class InnovationStats:
    """The magnitude |y| of the Kalman innovation, in cm: its mean and variance (cm^2)."""

    samples: int
    mean_cm: float
    variance_cm2: float


def innovation_stats(innovations_m: np.ndarray) -> InnovationStats:
    """`innovations_m`: (N, 2) residuals z - H x-bar in metres."""
    y = np.asarray(innovations_m, float).reshape(-1, 2)
    if len(y) == 0:
        return InnovationStats(0, math.nan, math.nan)
    norm_cm = 100.0 * np.hypot(y[:, 0], y[:, 1])
    return InnovationStats(len(y), float(norm_cm.mean()), float(norm_cm.var()))


@dataclass(frozen=True)
class NisConsistency:
    """Normalised innovation squared against chi2(dof): its mean (dof if consistent), the share
    of samples inside the two-sided `confidence` band (`confidence` if consistent), and whether
    the mean lies inside the band of the average of that many chi2 samples."""

    samples: int
    dof: int
    mean: float
    share_in_band: float
    mean_band: tuple[float, float]
    consistent: bool


def nis_consistency(nis: Sequence[float], dof: int = 2, confidence: float = 0.95) -> NisConsistency:
    values = np.asarray(nis, float)
    n = len(values)
    if n == 0:
        return NisConsistency(0, dof, math.nan, math.nan, (math.nan, math.nan), False)
    tail = (1.0 - confidence) / 2.0
    lo, hi = chi2.ppf(tail, dof), chi2.ppf(1.0 - tail, dof)
    share = float(np.mean((values >= lo) & (values <= hi)))
    band = (float(chi2.ppf(tail, dof * n) / n), float(chi2.ppf(1.0 - tail, dof * n) / n))
    mean = float(values.mean())
    return NisConsistency(n, dof, mean, share, band, band[0] <= mean <= band[1])


@dataclass(frozen=True)
class Reacquisition:
    """One stretch with the ball hidden (visible fraction under the threshold), and how long after
    it ended the tracker measured the ball again (None: never, within the run)."""

    hidden_from_s: float
    hidden_to_s: float
    reacquired_after_s: float | None


def reacquisitions(
    t_s: Sequence[float] | np.ndarray,
    visible: Sequence[float] | np.ndarray,
    tracking: Sequence[bool] | np.ndarray,
    threshold: float = 0.5,
    min_frames: int = 3,
) -> list[Reacquisition]:
    """Every hidden stretch of at least `min_frames` frames after the ball was first seen:
    the time from the first visible frame after it to the first tracked frame from there."""
    t = np.asarray(t_s, float)
    seen = np.asarray(visible, float) >= threshold
    ok = np.asarray(tracking, bool)
    out: list[Reacquisition] = []
    k = int(np.argmax(seen)) if seen.any() else len(t)
    while k < len(t):
        if seen[k]:
            k += 1
            continue
        start = k
        while k < len(t) and not seen[k]:
            k += 1
        if k - start < min_frames or k >= len(t):
            continue
        later = np.flatnonzero(ok[k:])
        after = None if later.size == 0 else float(t[k + later[0]] - t[k])
        out.append(Reacquisition(float(t[start]), float(t[k]), after))
    return out


def angle_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b wrapped to (-pi, pi]."""
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


def point_in_box(p: tuple[float, float], box: Box) -> bool:
    return box[0] <= p[0] <= box[2] and box[1] <= p[1] <= box[3]


@dataclass(frozen=True)
class HitCounts:
    """Detections scored against labelled ball boxes: a hit is a detection whose centre lies in
    a ball box; every other detection is false."""

    images: int
    with_ball: int
    hits: int
    false_detections: int
    misses: int  # images with a ball and no detection in it

    @property
    def hit_rate(self) -> float:
        return self.hits / self.with_ball if self.with_ball else math.nan

    @property
    def false_per_image(self) -> float:
        return self.false_detections / self.images if self.images else math.nan


def score_detections(
    detections: Sequence[Sequence[tuple[float, float]]], boxes: Sequence[Sequence[Box]]
) -> HitCounts:
    """Per image: the detections' centres and the ball boxes. An image counts one hit at most."""
    if len(detections) != len(boxes):
        raise ValueError(f"{len(detections)} detection lists for {len(boxes)} images")
    hits = false = misses = with_ball = 0
    for points, image_boxes in zip(detections, boxes, strict=True):
        with_ball += bool(image_boxes)
        inside = [any(point_in_box(p, b) for b in image_boxes) for p in points]
        hits += any(inside)
        misses += bool(image_boxes) and not any(inside)
        false += sum(not i for i in inside)
    return HitCounts(len(boxes), with_ball, hits, false, misses)


@dataclass(frozen=True)
class FollowStats:
    """The follower's closed-loop figures over one scenario."""

    frames: int
    min_clearance_m: float
    collisions: int  # frames in which the robot touched an obstacle
    in_view_share: float  # frames where some camera sees part of the target (truth)
    detected_share: float  # frames where the follower detected the target
    distance_error_mean_m: float  # true distance - following distance, while following
    distance_error_rms_m: float


def follow_stats(
    clearance_m: Sequence[float] | np.ndarray,
    collided: Sequence[bool] | np.ndarray,
    visible: Sequence[float] | np.ndarray,
    detected: Sequence[bool] | np.ndarray,
    distance_m: Sequence[float] | np.ndarray,
    following: Sequence[bool] | np.ndarray,
    follow_distance_m: float,
) -> FollowStats:
    n = len(clearance_m)
    if n == 0:
        raise ValueError("no frames to score")
    err = np.asarray(distance_m, float)[np.asarray(following, bool)] - follow_distance_m
    return FollowStats(
        frames=n,
        min_clearance_m=float(np.min(clearance_m)),
        collisions=int(np.sum(np.asarray(collided, bool))),
        in_view_share=float(np.mean(np.asarray(visible, float) > 0.0)),
        detected_share=float(np.mean(np.asarray(detected, bool))),
        distance_error_mean_m=float(err.mean()) if err.size else math.nan,
        distance_error_rms_m=float(np.sqrt(np.mean(err**2))) if err.size else math.nan,
    )
