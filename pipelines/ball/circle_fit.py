"""Least-squares circles through a blob's outline: ODM's centre and radius of the ball
(`OdmConfig.centre = "fit"`), beyond the paper's moment centroid, which in dim light is the lit
cap's (bench/dim_light.py)."""

from __future__ import annotations

import math

import numpy as np

CIRCLE_FIT_MIN_POINTS = 6  # fewer outline points: the enclosing circle instead of a fit
_FIT_ROUNDS = 5  # fit_outer_circle's refits at most


def fit_circle(points: np.ndarray) -> tuple[float, float, float]:
    """The least-squares circle (Kasa's algebraic fit) through (N, 2) points: (cx, cy, r).

    Solves x^2 + y^2 = 2 cx x + 2 cy y + c in the least-squares sense (its 3x3 normal
    equations, on coordinates centred for conditioning), r^2 = c + cx^2 + cy^2.
    """
    p = points.astype(np.float64)
    mean = p.mean(axis=0)
    q = p - mean
    a = np.column_stack([2.0 * q, np.ones(len(q))])
    try:
        cx, cy, c = np.linalg.solve(a.T @ a, a.T @ (q * q).sum(axis=1))
    except np.linalg.LinAlgError:  # collinear points: no circle
        return float(mean[0]), float(mean[1]), 0.0
    return (
        float(cx + mean[0]),
        float(cy + mean[1]),
        math.sqrt(max(float(c + cx * cx + cy * cy), 0.0)),
    )


def fit_outer_circle(points: np.ndarray, trim_px: float) -> tuple[float, float, float]:
    """The least-squares circle through the outermost of (N, 2) outline points: (cx, cy, r).

    Whatever the mask misses of a ball (its dark side, a washed-out highlight, an occluder's
    edge) lies inside the ball's silhouette, so the outline points more than trim_px inside the
    fitted circle are dropped and the circle fitted again, until the kept points stay the same
    (at most _FIT_ROUNDS times: on a blob that is no circle it would creep on).
    """
    kept = np.ones(len(points), bool)
    cx, cy, r = fit_circle(points)
    for _ in range(_FIT_ROUNDS):
        inside = np.hypot(points[:, 0] - cx, points[:, 1] - cy) < r - trim_px
        if inside.sum() > len(points) - CIRCLE_FIT_MIN_POINTS or np.array_equal(~inside, kept):
            break
        kept = ~inside
        cx, cy, r = fit_circle(points[kept])
    return cx, cy, r
