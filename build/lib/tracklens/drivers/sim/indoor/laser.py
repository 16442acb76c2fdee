"""The planar laser: ray casting at its height against the walls, the furniture's and cones'
cross-sections and the person's legs; Gaussian range noise; no return beyond range_max (inf)."""

from __future__ import annotations

import math

import numpy as np
from tracklens.drivers.messages import LaserScan

from .raycast import cast
from .solids import Solid, polygon_edges
from .specs import LaserSpec


def static_edges(spec: LaserSpec, wall_edges: np.ndarray, solids: tuple[Solid, ...]) -> np.ndarray:
    parts = [wall_edges]
    for s in solids:
        sec = s.section(spec.z_m)
        if sec is not None:
            parts.append(polygon_edges(sec))
    return np.vstack(parts)


def scan(
    spec: LaserSpec,
    stamp_ns: int,
    pose: tuple[float, float, float],
    edges: np.ndarray,
    rng: np.random.Generator,
) -> LaserScan:
    x, y, th = pose
    origin = np.array([x + spec.x_m * math.cos(th), y + spec.x_m * math.sin(th)])
    r = cast(origin, th + spec.angles(), edges)
    r = r + spec.range_sigma_m * rng.standard_normal(len(r))
    r = np.where(np.isfinite(r) & (r <= spec.range_max), np.maximum(r, 0.0), np.inf)
    return LaserScan(stamp_ns, spec.angle_min, spec.angle_increment, r.astype(np.float32),
                     spec.range_max)  # fmt: skip
