"""2D ray casting against line segments (vectorised): the laser, and the paint order."""

from __future__ import annotations

import numpy as np


def ray_segment_t(origin: np.ndarray, dirs: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(A, E) distances along unit rays ``dirs`` (A, 2) from ``origin`` (2,) to the segments
    ``edges`` (E, 4) = (x0, y0, x1, y1); inf where a ray misses a segment."""
    if len(edges) == 0:
        return np.full((len(dirs), 0), np.inf)
    p = edges[:, :2] - origin  # (E, 2)
    e = edges[:, 2:] - edges[:, :2]
    dx, dy = dirs[:, 0:1], dirs[:, 1:2]  # (A, 1)
    den = dx * e[:, 1] - dy * e[:, 0]  # cross(d, e), (A, E)
    t_num = p[:, 0] * e[:, 1] - p[:, 1] * e[:, 0]  # cross(p, e), (E,)
    s_num = p[:, 0] * dy - p[:, 1] * dx  # cross(p, d), (A, E)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_num / den
        s = s_num / den
    ok = (np.abs(den) > 1e-12) & (s >= 0.0) & (s <= 1.0) & (t > 0.0)
    return np.where(ok, t, np.inf)


def cast(origin: np.ndarray, angles: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(A,) nearest hit distance of each ray at world ``angles`` (inf: no hit)."""
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    t = ray_segment_t(origin, dirs, edges)
    return t.min(axis=1) if t.shape[1] else np.full(len(angles), np.inf)
