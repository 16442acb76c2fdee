"""Oriented boxes standing on the field (robots, goal posts, boards): polygons and ray hits."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .camera import CameraPose

NEAR_Z = 0.05  # near clipping plane, metres along the optical axis
_SHIFT = 4
_F = float(1 << _SHIFT)

# Face corner indices (into Box.corners order) and outward normals in the box frame.
_FACES = (
    ((1, 3, 7, 5), (1.0, 0.0, 0.0)),
    ((0, 4, 6, 2), (-1.0, 0.0, 0.0)),
    ((2, 6, 7, 3), (0.0, 1.0, 0.0)),
    ((0, 1, 5, 4), (0.0, -1.0, 0.0)),
    ((4, 5, 7, 6), (0.0, 0.0, 1.0)),
)  # the bottom face is never seen (it is on or above the floor, the camera is higher)


_FACE_IDX = [list(idx) for idx, _ in _FACES]
_NORMALS = np.array([n for _, n in _FACES])


@dataclass(frozen=True)
class Box:
    """A box of size (sx, sy, sz) centred at (cx, cy), bottom at height z0, rotated by yaw."""

    cx: float
    cy: float
    yaw: float
    sx: float
    sy: float
    sz: float
    z0: float = 0.0
    bgr: tuple[float, float, float] = (34.0, 34.0, 36.0)

    def _rot(self) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def corners(self) -> np.ndarray:
        """(8, 3) field-frame corners; index bits: x (1), y (2), z (4)."""
        i = np.arange(8)
        local = np.stack(
            [
                ((i & 1) - 0.5) * self.sx,
                (((i >> 1) & 1) - 0.5) * self.sy,
                ((i >> 2) & 1) * self.sz + self.z0,
            ],
            axis=1,
        )
        return local @ self._rot().T + np.array([self.cx, self.cy, 0.0])

    def ray_hits(self, origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Ray parameter t of the first hit (inf on a miss) for rays origin + t * dirs."""
        R = self._rot()
        centre = np.array([self.cx, self.cy, self.z0 + self.sz / 2])
        o = R.T @ (origin - centre)
        d = dirs @ R  # row-vector form of R^T d
        half = np.array([self.sx, self.sy, self.sz]) / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (-half - o) * inv
            t2 = (half - o) * inv
        tnear = np.minimum(t1, t2).max(axis=-1)
        tfar = np.maximum(t1, t2).min(axis=-1)
        hit = (tnear <= tfar) & (tfar > 0)
        return np.where(hit, np.maximum(tnear, 0.0), np.inf)


def _clip_plane(poly: np.ndarray, n: np.ndarray, d: float) -> np.ndarray:
    """Keep the part of a polygon (N, 3) with n . p + d >= 0 (Sutherland-Hodgman, one plane)."""
    out = []
    s = poly @ n + d
    m = len(poly)
    for k in range(m):
        j = (k + 1) % m
        if s[k] >= 0:
            out.append(poly[k])
        if (s[k] >= 0) != (s[j] >= 0):
            out.append(poly[k] + (s[k] / (s[k] - s[j])) * (poly[j] - poly[k]))
    return np.array(out) if out else np.zeros((0, 3))


def frustum_planes(pose: CameraPose, margin: float = 8.0) -> np.ndarray:
    """(5, 4) planes (n, d) in the optical frame; inside is n . p + d >= 0. The side planes sit
    ``margin`` pixels outside the image."""
    cam = pose.camera
    return np.array(
        [
            [0.0, 0.0, 1.0, -NEAR_Z],
            [cam.fx, 0.0, cam.cx + margin, 0.0],
            [-cam.fx, 0.0, cam.width - 1 - cam.cx + margin, 0.0],
            [0.0, cam.fy, cam.cy + margin, 0.0],
            [0.0, -cam.fy, cam.height - 1 - cam.cy + margin, 0.0],
        ]
    )


def clip_frustum(pc: np.ndarray, pose: CameraPose, margin: float = 8.0) -> np.ndarray:
    """Clip an optical-frame polygon to the view frustum (plus a margin in pixels), so that its
    projection is exact and bounded."""
    planes = frustum_planes(pose, margin)
    side = pc @ planes[:, :3].T + planes[:, 3]
    if (side >= 0).all():
        return pc
    for k in range(len(planes)):
        if (side[:, k] >= 0).all():
            continue
        pc = _clip_plane(pc, planes[k, :3], planes[k, 3])
        if len(pc) < 3:
            return np.zeros((0, 3))
        side = pc @ planes[:, :3].T + planes[:, 3]
    return pc


@dataclass(frozen=True)
class BoxGeometry:
    """Field-frame corners (N, 8, 3), face normals (N, 5, 3) and face centres (N, 5, 3)."""

    boxes: tuple[Box, ...]
    corners: np.ndarray
    normals: np.ndarray
    face_c: np.ndarray

    @classmethod
    def of(cls, boxes: tuple[Box, ...] | list[Box]) -> BoxGeometry:
        boxes = tuple(boxes)
        if not boxes:
            z = np.zeros((0, 5, 3))
            return cls(boxes, np.zeros((0, 8, 3)), z, z)
        a = np.array([(b.cx, b.cy, b.yaw, b.sx, b.sy, b.sz, b.z0) for b in boxes])
        c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
        R = np.zeros((len(boxes), 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        half = a[:, 3:6] / 2
        centre = np.column_stack([a[:, 0], a[:, 1], a[:, 6] + half[:, 2]])
        i = np.arange(8)
        signs = np.stack([(i & 1) - 0.5, ((i >> 1) & 1) - 0.5, ((i >> 2) & 1) - 0.5], axis=1)
        local = signs[None] * (2 * half)[:, None, :]  # (N, 8, 3)
        corners = np.einsum("nij,nkj->nki", R, local) + centre[:, None, :]
        normals = np.einsum("nij,kj->nki", R, _NORMALS)
        face_c = centre[:, None, :] + np.einsum("nij,nkj->nki", R, _NORMALS[None] * half[:, None])
        return cls(boxes, corners, normals, face_c)

    def concat(self, other: BoxGeometry) -> BoxGeometry:
        return BoxGeometry(
            self.boxes + other.boxes,
            np.concatenate([self.corners, other.corners]),
            np.concatenate([self.normals, other.normals]),
            np.concatenate([self.face_c, other.face_c]),
        )


def visible_faces(
    geom: BoxGeometry, pose: CameraPose, light_dir: np.ndarray
) -> list[tuple[int, list[tuple[np.ndarray, float]]]]:
    """For each box in view: (index, [(pixel polygon (N, 2), shade factor)] of its faces that
    face the camera, clipped to the view)."""
    n = len(geom.boxes)
    if n == 0:
        return []
    pc = pose.to_optical(geom.corners.reshape(-1, 3)).reshape(n, 8, 3)
    planes = frustum_planes(pose)
    side = pc @ planes[:, :3].T + planes[:, 3]  # (N, 8, 5)
    out_of_view = (side < 0).all(axis=1).any(axis=1)
    inside = (side >= 0).all(axis=(1, 2))
    facing = np.einsum("nkj,nkj->nk", geom.normals, pose.C - geom.face_c) > 0
    shades = 0.55 + 0.45 * np.maximum(geom.normals @ light_dir, 0.0)
    out = []
    for b in np.nonzero(~out_of_view)[0]:
        faces = []
        for k in np.nonzero(facing[b])[0]:
            poly = pc[b, _FACE_IDX[k]]
            if not inside[b]:
                poly = clip_frustum(poly, pose)
                if len(poly) < 3:
                    continue
            faces.append((pose.project_optical(poly), float(shades[b, k])))
        if faces:
            out.append((int(b), faces))
    return out


def draw_polygon(img: np.ndarray, poly: np.ndarray, bgr: tuple[float, ...]) -> None:
    """Anti-aliased fill with sub-pixel vertices (the polygon is already frustum-clipped)."""
    cv2.fillPoly(img, [np.round(poly * _F).astype(np.int32)], bgr, cv2.LINE_AA, _SHIFT)


def polygon_bbox(polys: list[np.ndarray]) -> tuple[float, float, float, float] | None:
    if not polys:
        return None
    allp = np.concatenate(polys)
    return allp[:, 0].min(), allp[:, 1].min(), allp[:, 0].max(), allp[:, 1].max()
