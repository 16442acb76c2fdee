"""Geometry and colour helpers shared by the blueprints: pure numpy, no rerun.

Top-down mapping (used by every robot-frame view). The robot frame is x forward, y left (metres,
seen from above). Rerun's `Spatial2DView` draws x to the right and y down, so a robot-frame point
(x, y) is drawn at screen (sx, sy) = (-y, -x): forward is up, left is left. `topdown` applies it;
covariances transform with the same matrix, but it is simpler (and exact) to build polygons in the
robot frame and map their points.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

# Robot frame (x forward, y left) -> Spatial2DView screen (x right, y down).
TOPDOWN = np.array([[0.0, -1.0], [-1.0, 0.0]])

# Two-sided 95% bounds of a chi-square with 2 degrees of freedom (the NIS of a 2D measurement).
# Its CDF is 1 - exp(-x/2), so the quantile of p is -2 ln(1 - p).
CHI2_2_LOWER_95 = -2.0 * math.log(1.0 - 0.025)  # 0.0506
CHI2_2_UPPER_95 = -2.0 * math.log(1.0 - 0.975)  # 7.378


def topdown(points: np.ndarray) -> np.ndarray:
    """Map robot-frame points (..., 2), metres, to Spatial2DView coordinates: (x, y) -> (-y, -x)."""
    p = np.asarray(points, dtype=np.float64)
    return np.stack([-p[..., 1], -p[..., 0]], axis=-1)


def circle_polygon(centre: tuple[float, float], radius: float, n: int = 32) -> np.ndarray:
    """A closed polygon (n + 1, 2) around centre; the last point repeats the first."""
    t = np.linspace(0.0, 2.0 * math.pi, n + 1)
    t[-1] = 0.0
    return np.column_stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)]).astype(
        np.float64
    )


def ellipse_axes(cov: np.ndarray, n_sigma: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """Semi-axis lengths (major first) and their unit directions (columns) of the n-sigma ellipse.

    Negative eigenvalues from round-off are clipped to zero.
    """
    c = np.asarray(cov, dtype=np.float64)[:2, :2]
    c = 0.5 * (c + c.T)
    w, v = np.linalg.eigh(c)  # ascending
    order = np.argsort(w)[::-1]
    w = np.clip(w[order], 0.0, None)
    return n_sigma * np.sqrt(w), v[:, order]


def covariance_ellipse(
    mean: np.ndarray, cov: np.ndarray, n_sigma: float = 2.0, n: int = 48
) -> np.ndarray:
    """Closed polygon (n + 1, 2) of the n-sigma contour {p : (p-m)' C^-1 (p-m) = n_sigma^2}.

    From the eigen-decomposition C = V diag(w) V': p = m + V diag(n_sigma sqrt(w)) (cos t, sin t).
    """
    axes, vecs = ellipse_axes(cov, n_sigma)
    pts = (vecs @ (axes[:, None] * _unit_circle(n))).T
    return pts + np.asarray(mean, dtype=np.float64)[:2]


@lru_cache(maxsize=8)
def _unit_circle(n: int) -> np.ndarray:
    """(2, n + 1) closed unit circle, cos and sin rows; the last column repeats the first."""
    t = np.linspace(0.0, 2.0 * math.pi, n + 1)
    t[-1] = 0.0
    unit = np.stack([np.cos(t), np.sin(t)])
    unit.setflags(write=False)
    return unit


def closed(contour: np.ndarray) -> np.ndarray:
    """An (N, 2) contour as a closed strip (first point appended), float32 for rerun."""
    c = np.asarray(contour).reshape(-1, 2)
    if len(c) == 0:
        return c.astype(np.float32)
    return np.concatenate([c, c[:1]]).astype(np.float32)


def hue_rgb(hue: float, saturation: float = 1.0, value: float = 1.0) -> tuple[int, int, int]:
    """RGB (0..255) of an OpenCV hue (0..180) at the given saturation and value (0..1)."""
    h = (float(hue) % 180.0) / 30.0  # sector 0..6
    c = value * saturation
    x = c * (1.0 - abs(h % 2.0 - 1.0))
    m = value - c
    sector = int(h) % 6
    r, g, b = [(c, x, 0), (x, c, 0), (0, c, x), (0, x, c), (x, 0, c), (c, 0, x)][sector]
    return (round(255 * (r + m)), round(255 * (g + m)), round(255 * (b + m)))
