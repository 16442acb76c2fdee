"""The robot's rectangular footprint against the obstacles' 2D outlines: clearance, overlap."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .solids import polygon_edges
from .specs import ROBOT_LENGTH_M, ROBOT_WIDTH_M

HALF = np.array([ROBOT_LENGTH_M / 2, ROBOT_WIDTH_M / 2])
_CORNERS = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], float) * HALF
_RECT_EDGES = polygon_edges(_CORNERS)


@dataclass(frozen=True)
class Obstacles:
    """Everything the robot can hit: wall segments and furniture/cone outlines (convex, CCW)."""

    edges: np.ndarray  # (E, 4) all segments (walls and polygon edges)
    polygons: tuple[np.ndarray, ...]  # convex outlines (for containment)

    @classmethod
    def of(cls, wall_edges: np.ndarray, polygons: list[np.ndarray]) -> Obstacles:
        edges = [wall_edges] + [polygon_edges(p) for p in polygons]
        return cls(np.vstack(edges) if edges else np.zeros((0, 4)), tuple(polygons))

    def near(self, xy: tuple[float, float], radius: float) -> Obstacles:
        """The subset of edges within ``radius`` of a point (a cheap pre-filter)."""
        p = np.asarray(xy, float)
        a, b = self.edges[:, :2], self.edges[:, 2:]
        d = _point_segment(p[None, :], a, b)[0]
        return Obstacles(self.edges[d <= radius], self.polygons)


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(P, E) distances from points p (P, 2) to segments a-b (E, 2)."""
    ab = b - a
    L2 = np.maximum((ab**2).sum(axis=1), 1e-18)
    ap = p[:, None, :] - a[None]
    t = np.clip((ap * ab[None]).sum(axis=2) / L2, 0.0, 1.0)
    q = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None, :] - q, axis=2)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


def _segments_cross(s: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(S, R) whether segments s (S, 4) and r (R, 4) intersect (touching counts)."""
    p1, p2 = s[:, None, :2], s[:, None, 2:]
    q1, q2 = r[None, :, :2], r[None, :, 2:]
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    return (d1 * d2 <= 0) & (d3 * d4 <= 0)


def clearance(obstacles: Obstacles, pose: tuple[float, float, float]) -> float:
    """Distance from the footprint rectangle at ``pose`` to the nearest obstacle; 0 when they
    touch or overlap."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    if len(obstacles.edges) == 0:
        return math.inf
    # obstacle segments in the robot frame
    e = obstacles.edges.reshape(-1, 2, 2) - (x, y)
    e = e @ np.array([[c, -s], [s, c]])  # row form of R^T
    a, b = e[:, 0], e[:, 1]
    ends = np.vstack([a, b])
    inside = (np.abs(ends) <= HALF).all(axis=1)
    if inside.any() or _segments_cross(e.reshape(-1, 4), _RECT_EDGES).any():
        return 0.0
    if any(_contains(p, (x, y)) for p in obstacles.polygons):
        return 0.0
    q = np.maximum(np.abs(ends) - HALF, 0.0)
    d_ends = float(np.sqrt((q**2).sum(axis=1)).min())
    d_corners = float(_point_segment(_CORNERS, a, b).min())
    return min(d_ends, d_corners)


def _contains(poly: np.ndarray, p: tuple[float, float]) -> bool:
    """Point in a convex CCW polygon."""
    a, b = poly, np.roll(poly, -1, axis=0)
    return bool((_cross(a, b, np.asarray(p, float)[None, :]) >= 0).all())


def footprint(pose: tuple[float, float, float]) -> np.ndarray:
    """(4, 2) world corners of the footprint."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return _CORNERS @ np.array([[c, s], [-s, c]]) + (x, y)
