"""The world's solid things: convex prisms and frusta standing on the floor, and one-sided
walls, as render faces and as 2D footprints (for the laser, clearance and paint order).

World frame: x, y on the floor, z up. Footprints are convex and counter-clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .colours import BGR

# Labels of faces in the truth masks (0: anything else).
LABEL_NONE = 0
LABEL_SHIRT = 1


@dataclass(frozen=True)
class Face:
    """A planar convex polygon (n, 3) with its outward normal, albedo and label."""

    verts: np.ndarray
    normal: np.ndarray
    bgr: BGR
    label: int = LABEL_NONE


@dataclass(frozen=True)
class Solid:
    """A convex prism from z0 to z1 over a convex CCW ``footprint`` (n, 2); the top is the
    footprint scaled by ``top_scale`` about its centroid (a frustum when < 1)."""

    footprint: np.ndarray
    z0: float
    z1: float
    bgr: BGR
    top_scale: float = 1.0
    label: int = LABEL_NONE

    @property
    def centre(self) -> np.ndarray:
        return self.footprint.mean(axis=0)

    def section(self, z: float) -> np.ndarray | None:
        """The horizontal cross-section at height z, or None if the solid does not reach z."""
        if not self.z0 <= z <= self.z1:
            return None
        k = (z - self.z0) / max(self.z1 - self.z0, 1e-9)
        scale = 1.0 + (self.top_scale - 1.0) * k
        c = self.centre
        return c + (self.footprint - c) * scale

    def face_arrays(self, k_max: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised faces: vertices (m, k_max, 3) padded by repeating the last vertex,
        vertex counts (m,) and outward unit normals (m, 3); the sides, then the top."""
        fp = self.footprint
        n = len(fp)
        c = self.centre
        top = c + (fp - c) * self.top_scale
        b3 = np.column_stack([fp, np.full(n, self.z0)])
        t3 = np.column_stack([top, np.full(n, self.z1)])
        j = np.roll(np.arange(n), -1)
        quads = np.stack([b3, b3[j], t3[j], t3], axis=1)  # (n, 4, 3)
        nrm = np.cross(quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0])
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        has_top = self.top_scale > 0.0
        m = n + int(has_top)
        verts = np.empty((m, k_max, 3))
        verts[:n, :4] = quads
        verts[:n, 4:] = quads[:, 3:4]
        nv = np.full(m, 4)
        normals = np.zeros((m, 3))
        normals[:n] = nrm
        if has_top:
            verts[n, :n] = t3
            verts[n, n:] = t3[-1]
            nv[n] = n
            normals[n] = (0.0, 0.0, 1.0)
        return verts, nv, normals

    def faces(self) -> list[Face]:
        verts, nv, normals = self.face_arrays(max(4, len(self.footprint)))
        return [Face(verts[i, : nv[i]], normals[i], self.bgr, self.label) for i in range(len(nv))]


def box(
    cx: float,
    cy: float,
    sx: float,
    sy: float,
    height: float,
    bgr: BGR,
    *,
    yaw: float = 0.0,
    z0: float = 0.0,
    label: int = LABEL_NONE,
) -> Solid:
    """A box of size sx by sy (along its own axes, rotated by yaw), from z0 to z0 + height."""
    local = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * (sx, sy)
    c, s = math.cos(yaw), math.sin(yaw)
    fp = local @ np.array([[c, s], [-s, c]]) + (cx, cy)
    return Solid(fp, z0, z0 + height, bgr, label=label)


def cylinder(
    cx: float,
    cy: float,
    rx: float,
    height: float,
    bgr: BGR,
    *,
    ry: float | None = None,
    yaw: float = 0.0,
    z0: float = 0.0,
    sides: int = 12,
    top_scale: float = 1.0,
    label: int = LABEL_NONE,
) -> Solid:
    """An (elliptic) cylinder as a regular prism of ``sides`` sides; a frustum if top_scale < 1."""
    ry = rx if ry is None else ry
    a = (np.arange(sides) + 0.5) * (2 * math.pi / sides)
    local = np.column_stack([rx * np.cos(a), ry * np.sin(a)])
    c, s = math.cos(yaw), math.sin(yaw)
    fp = local @ np.array([[c, s], [-s, c]]) + (cx, cy)
    return Solid(fp, z0, z0 + height, bgr, top_scale=top_scale, label=label)


@dataclass(frozen=True)
class Decal:
    """A rectangle painted on a wall: from s0 to s1 metres along it, z0 to z1 high."""

    s0: float
    s1: float
    z0: float
    z1: float
    bgr: BGR


@dataclass(frozen=True)
class Wall:
    """A one-sided vertical wall from p0 to p1 (floor to ``height``), seen from its left side
    (the inside of a counter-clockwise floor plan)."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    height: float
    bgr: BGR
    decals: tuple[Decal, ...] = field(default=())

    @property
    def length(self) -> float:
        return math.dist(self.p0, self.p1)

    def faces(self) -> list[Face]:
        p0, p1 = np.array(self.p0, float), np.array(self.p1, float)
        d = (p1 - p0) / self.length
        inward = np.array([-d[1], d[0]])
        nrm = np.array([inward[0], inward[1], 0.0])

        def quad(s0: float, s1: float, z0: float, z1: float, off: float) -> np.ndarray:
            a, b = p0 + d * s0 + inward * off, p0 + d * s1 + inward * off
            return np.array([[*a, z0], [*b, z0], [*b, z1], [*a, z1]])

        out = [Face(quad(0.0, self.length, 0.0, self.height, 0.0), nrm, self.bgr)]
        for k, dec in enumerate(self.decals):  # painted over the wall, in order
            out.append(Face(quad(dec.s0, dec.s1, dec.z0, dec.z1, 0.004 * (k + 1)), nrm, dec.bgr))
        return out


def polygon_edges(poly: np.ndarray) -> np.ndarray:
    """(n, 4) edges (x0, y0, x1, y1) of a closed polygon (n, 2)."""
    return np.hstack([poly, np.roll(poly, -1, axis=0)])


def wall_edges(walls: list[Wall] | tuple[Wall, ...]) -> np.ndarray:
    if not walls:
        return np.zeros((0, 4))
    return np.array([(*w.p0, *w.p1) for w in walls], float)
