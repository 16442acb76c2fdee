"""Renders one pan/tilt camera's image of the indoor world, and the shirt's truth mask.

Order of painting: ceiling (a flat fill above the horizon), the floor (a wrapped texture warp),
the ceiling light panels, then every solid thing (walls with their skirting, doors and boards;
furniture; cones; the person) far to near. "Far to near" is a true visibility order, not a
distance sort: every thing stands on the floor, so one hides another only if it is nearer along
the same horizontal ray. Rays sampled across the view (0.6 degree steps) against the things'
floor outlines give the pairwise "in front of" relation; a topological sort of it is the paint
order (ties and anything too small to be sampled fall back to distance). Within the person,
legs go first (the torso overlaps their tops), then the other parts far to near.

Faces are projected with the ball simulator's ``CameraPose``, clipped to the view frustum with
its ``clip_frustum`` and filled anti-aliased with its ``draw_polygon``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..boxes import _SHIFT, NEAR_Z, _clip_plane, clip_frustum, frustum_planes
from ..camera import CameraPose
from ..lighting import apply_gains
from ..noise import add_noise
from . import colours as pal
from .building import illumination, light_panels
from .floor import FloorTexture, draw_floor, floor_texture
from .lighting import face_factor
from .raycast import ray_segment_t
from .solids import LABEL_SHIRT, Face, Solid, Wall, polygon_edges

K_MAX = 12  # vertices per face, padded
_F = float(1 << _SHIFT)
GUARD_PX = 1500.0  # fillPoly clips cheaply within this band around the image
_SAMPLES = np.linspace(-0.62, 0.62, 125)  # ray azimuths about the camera heading, rad


@dataclass
class FaceSet:
    """Faces packed for vectorised culling: vertices padded by repeating the last one."""

    verts: np.ndarray  # (F, K, 3)
    nv: np.ndarray  # (F,)
    normal: np.ndarray  # (F, 3)
    centre: np.ndarray  # (F, 3)
    colour: np.ndarray  # (F, 3) albedo x shading x local light
    label: np.ndarray  # (F,)
    thing: np.ndarray  # (F,) the paint-order unit each face belongs to
    part: np.ndarray  # (F,) person part (-1 elsewhere)

    @classmethod
    def pack(cls, faces: list[tuple[Face, int, int]]) -> FaceSet:
        F = len(faces)
        verts = np.zeros((F, K_MAX, 3))
        nv = np.zeros(F, int)
        for i, (f, _, _) in enumerate(faces):
            n = len(f.verts)
            verts[i, :n] = f.verts
            verts[i, n:] = f.verts[-1]
            nv[i] = n
        return cls.build(
            verts,
            nv,
            np.array([f.normal for f, _, _ in faces]).reshape(F, 3),
            np.array([f.bgr for f, _, _ in faces], float).reshape(F, 3),
            np.array([f.label for f, _, _ in faces], int),
            np.array([t for _, t, _ in faces], int),
            np.array([p for _, _, p in faces], int),
        )

    @classmethod
    def of_solids(cls, solids: list[Solid], thing: list[int], part: list[int]) -> FaceSet:
        arrs = [s.face_arrays(K_MAX) for s in solids]
        counts = [len(a[1]) for a in arrs]
        rep = lambda vals: np.repeat(np.asarray(vals), counts, axis=0)  # noqa: E731
        return cls.build(
            np.concatenate([a[0] for a in arrs]),
            np.concatenate([a[1] for a in arrs]),
            np.concatenate([a[2] for a in arrs]),
            rep([s.bgr for s in solids]).astype(float),
            rep([s.label for s in solids]),
            rep(thing),
            rep(part),
        )

    @classmethod
    def build(cls, verts, nv, normal, albedo, label, thing, part) -> FaceSet:
        F = len(nv)
        # the centroid of the real vertices (the padding repeats the last one)
        k = np.arange(K_MAX)[None, :] < nv[:, None]
        centre = (verts * k[..., None]).sum(axis=1) / np.maximum(nv, 1)[:, None]
        colour = albedo * face_factor(normal, centre)[:, None] if F else albedo
        return cls(verts, nv, normal, centre, colour, label, thing, part)


def _split_wall(wall: Wall, piece: float = 3.0) -> list[Face]:
    """The wall's faces, the wall itself cut into pieces (each lit by the light at its centre)
    overlapping by 2 cm so that anti-aliased seams do not show; decals whole."""
    faces = wall.faces()
    out = []
    for f in faces[:1]:
        a, b = f.verts[0], f.verts[1]
        L = float(np.linalg.norm(b[:2] - a[:2]))
        n = max(1, math.ceil(L / piece))
        d = (b - a) / L
        z0, z1 = f.verts[0, 2], f.verts[2, 2]
        for k in range(n):
            s0, s1 = max(0.0, k * L / n - 0.02), min(L, (k + 1) * L / n + 0.02)
            p0, p1 = a + d * s0, a + d * s1
            q = np.array([[p0[0], p0[1], z0], [p1[0], p1[1], z0], [p1[0], p1[1], z1],
                          [p0[0], p0[1], z1]])  # fmt: skip
            out.append(Face(q, f.normal, f.bgr, f.label))
    return out + faces[1:]


def _circle(c: np.ndarray, r: float, n: int = 6) -> np.ndarray:
    a = np.arange(n) * (2 * math.pi / n)
    return np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)])


class StaticWorld:
    """The walls, panels and furniture, packed once per scenario."""

    def __init__(self, walls: tuple[Wall, ...], solids: tuple[Solid, ...]) -> None:
        faces: list[tuple[Face, int, int]] = []
        edges, owner, centres = [], [], []
        t = 0
        for w in walls:
            faces += [(f, t, -1) for f in _split_wall(w)]
            edges.append(np.array([[*w.p0, *w.p1]], float))
            owner.append(np.full(1, t))
            centres.append(np.mean([w.p0, w.p1], axis=0))
            t += 1
        for s in solids:
            faces += [(f, t, -1) for f in s.faces()]
            # the paint order needs only a coarse outline: round ones as hexagons
            fp = s.footprint[::2] if len(s.footprint) > 6 else s.footprint
            edges.append(polygon_edges(fp))
            owner.append(np.full(len(fp), t))
            centres.append(s.centre)
            t += 1
        self.n_things = t
        self.faces = FaceSet.pack(faces)
        self.edges = np.vstack(edges)
        self.edge_owner = np.concatenate(owner)
        self.thing_centre = np.array(centres)
        panels = [Face(q, np.array([0.0, 0.0, -1.0]), pal.CEILING_LIGHT) for q in light_panels()]
        self.panels = FaceSet.pack([(f, -1, -1) for f in panels])
        self.panels.colour[:] = pal.CEILING_LIGHT  # emissive
        self.colours = [tuple(c) for c in self.faces.colour.tolist()]


@dataclass
class PersonFrame:
    """The person's faces at one instant (shared by both cameras)."""

    faces: FaceSet
    part_centre: np.ndarray  # (P, 3)
    part_leg: np.ndarray  # (P,) bool
    outline: np.ndarray  # (n, 2) footprint for the paint order


def person_frame(parts: list, centre_xy: np.ndarray, radius: float) -> PersonFrame:
    solids = [p.solid for p in parts]
    faces = FaceSet.of_solids(solids, [-2] * len(parts), list(range(len(parts))))
    centres = np.array([[*s.centre, 0.5 * (s.z0 + s.z1)] for s in solids])
    return PersonFrame(faces, centres, np.array([p.leg for p in parts]), _circle(centre_xy, radius))


@dataclass
class CameraImage:
    image: np.ndarray | None  # BGR uint8, or None when only the truth was asked for
    target_mask: np.ndarray  # bool
    visible_fraction: float


def _paint_order(front: np.ndarray, key: np.ndarray) -> list[int]:
    """Indices such that every thing comes after all the things it is in front of; among
    unconstrained ones, the farther (larger key) first. Cycles are broken by distance."""
    n = len(key)
    remaining = np.ones(n, bool)
    order: list[int] = []
    while remaining.any():
        waits = (front & remaining[None, :]).any(axis=1)
        ready = remaining & ~waits
        if not ready.any():
            idx = np.nonzero(remaining)[0]
            ready = np.zeros(n, bool)
            ready[idx[np.argmax(key[idx])]] = True
        idx = np.nonzero(ready)[0]
        idx = idx[np.argsort(-key[idx], kind="stable")]
        order += idx.tolist()
        remaining[idx] = False
    return order


class IndoorRenderer:
    def __init__(self, world: StaticWorld) -> None:
        self.world = world
        self.floor: FloorTexture = floor_texture()

    @staticmethod
    def _polygons(
        pose: CameraPose, fs: FaceSet, pc: np.ndarray, idx: np.ndarray
    ) -> dict[int, np.ndarray]:
        """Fixed-point pixel polygons of faces ``idx``. Faces in front of the near plane whose
        projection stays within a guard band are projected together and left to fillPoly's
        own clipping; the rest are clipped to the view frustum first."""
        cam = pose.camera
        out: dict[int, np.ndarray] = {}
        if len(idx) == 0:
            return out
        p = pc[idx]
        z = p[..., 2]
        z_ok = (z > NEAR_Z).all(axis=1)
        zs = np.where(z > NEAR_Z, z, 1.0)
        uv = np.stack([cam.fx * p[..., 0] / zs + cam.cx, cam.fy * p[..., 1] / zs + cam.cy], -1)
        direct = z_ok & (np.abs(uv - (cam.cx, cam.cy)) < GUARD_PX).all(axis=(1, 2))
        ip = np.round(uv * _F).astype(np.int32)
        for j in np.nonzero(direct)[0].tolist():
            i = int(idx[j])
            out[i] = ip[j, : fs.nv[i]]
        for j in np.nonzero(~direct)[0].tolist():
            i = int(idx[j])
            poly = clip_frustum(pc[i, : fs.nv[i]], pose)
            if len(poly) >= 3:
                out[i] = np.round(pose.project_optical(poly) * _F).astype(np.int32)
        return out

    @staticmethod
    def _cull(pose: CameraPose, fs: FaceSet):
        F = len(fs.nv)
        pc = pose.to_optical(fs.verts.reshape(-1, 3)).reshape(F, K_MAX, 3)
        planes = frustum_planes(pose)
        side = pc @ planes[:, :3].T + planes[:, 3]  # (F, K, 5)
        out = (side < 0).all(axis=1).any(axis=1)
        facing = np.einsum("fj,fj->f", fs.normal, pose.C - fs.centre) > 0
        return pc, facing & ~out, facing

    def render(
        self,
        pose: CameraPose,
        person: PersonFrame,
        gains_bgr: np.ndarray,
        noise: tuple[np.ndarray, np.ndarray] | None,
        *,
        image: bool = True,
    ) -> CameraImage:
        cam = pose.camera
        W, H = cam.width, cam.height
        img = np.empty((H, W, 3), np.uint8)
        mask = np.zeros((H, W), np.uint8)
        w = self.world
        if image:
            row0 = draw_floor(img, pose, self.floor)
            light = float(illumination(pose.C[None, :2])[0])
            img[:row0] = np.array(pal.CEILING) * light
            pcp, keep_p, _ = self._cull(pose, w.panels)
            polys = self._polygons(pose, w.panels, pcp, np.nonzero(keep_p)[0])
            for panel in polys.values():
                cv2.fillPoly(img, [panel], pal.CEILING_LIGHT, cv2.LINE_AA, _SHIFT)

        fs, pfs = w.faces, person.faces
        pc, keep, _ = self._cull(pose, fs)
        ppc, pkeep, pfacing = self._cull(pose, pfs)
        things = np.unique(fs.thing[keep])
        has_person = bool(pkeep.any())
        # paint order of the things in view (the person last in the list, index n)
        sel = np.isin(w.edge_owner, things)
        edges = w.edges[sel]
        owner = w.edge_owner[sel]
        n = len(things)
        if has_person:
            edges = np.vstack([edges, polygon_edges(person.outline)])
            owner = np.concatenate([owner, np.full(len(person.outline), -2)])
        heading = math.atan2(pose.R[2, 1], pose.R[2, 0])
        a = heading + _SAMPLES
        dirs = np.column_stack([np.cos(a), np.sin(a)])
        t = ray_segment_t(pose.C[:2], dirs, edges)  # (A, E)
        col = np.searchsorted(things, owner)
        col[owner == -2] = n
        m = n + int(has_person)
        # owners are contiguous, non-decreasing runs and every thing has an edge
        D = np.minimum.reduceat(t, np.searchsorted(col, np.arange(m)), axis=1) if m else t
        fin = np.isfinite(D)
        front = np.any(
            (D[:, :, None] + 1e-3 < D[:, None, :]) & fin[:, :, None] & fin[:, None, :], 0
        )
        np.fill_diagonal(front, False)
        centres = np.vstack([w.thing_centre[things], person.outline.mean(axis=0)[None]])[:m]
        key = np.where(fin.any(axis=0), np.where(fin, D, np.inf).min(axis=0), 0.0)
        key = np.where(fin.any(axis=0), key, np.linalg.norm(centres - pose.C[:2], axis=1))
        order = _paint_order(front, key)

        # faces of each thing, in their stored order
        kept = np.nonzero(keep)[0]
        polys = self._polygons(pose, fs, pc, kept)
        ppolys = self._polygons(pose, pfs, ppc, np.nonzero(pkeep)[0])
        by_thing: dict[int, list[int]] = {}
        for i in kept.tolist():
            by_thing.setdefault(int(fs.thing[i]), []).append(i)
        colours, pcolours = w.colours, [tuple(c) for c in pfs.colour.tolist()]
        shirt_started = False
        for o in order:
            if o == n:  # the person: legs first, then the other parts far to near
                dist = np.linalg.norm(person.part_centre - pose.C, axis=1)
                rank = np.lexsort((-dist, ~person.part_leg))
                pos = np.empty_like(rank)
                pos[rank] = np.arange(len(rank))
                idx = sorted(ppolys, key=lambda i: (pos[pfs.part[i]], i))
                src, P, cols = pfs, ppolys, pcolours
            else:
                idx = by_thing[int(things[o])]
                src, P, cols = fs, polys, colours
            for i in idx:
                poly = P.get(i)
                if poly is None:
                    continue
                if image:
                    cv2.fillPoly(img, [poly], cols[i], cv2.LINE_AA, _SHIFT)
                if src.label[i] == LABEL_SHIRT:
                    shirt_started = True
                    cv2.fillPoly(mask, [poly], 1, cv2.LINE_8, _SHIFT)
                elif shirt_started:
                    cv2.fillPoly(mask, [poly], 0, cv2.LINE_8, _SHIFT)

        area = self._shirt_area(pose, pfs, ppc, pfacing)
        visible = int(np.count_nonzero(mask))
        frac = min(1.0, visible / area) if area > 0 else 0.0
        if image:
            cv2.GaussianBlur(img, (3, 3), 0.6, dst=img)
            apply_gains(img, gains_bgr)
            if noise is not None:
                add_noise(img, noise)
        return CameraImage(img if image else None, mask.astype(bool), frac)

    @staticmethod
    def _shirt_area(pose: CameraPose, fs: FaceSet, pc: np.ndarray, facing: np.ndarray) -> float:
        """Projected area (px) of the shirt's camera-facing faces, clipped only by the near
        plane: what would be seen with nothing in the way and an unbounded image."""
        area = 0.0
        near_n = np.array([0.0, 0.0, 1.0])
        for i in np.nonzero(facing & (fs.label == LABEL_SHIRT))[0]:
            poly = pc[i, : fs.nv[i]]
            if (poly[:, 2] < NEAR_Z).any():
                poly = _clip_plane(poly, near_n, -NEAR_Z)
                if len(poly) < 3:
                    continue
            p = pose.project_optical(poly)
            x, y = p[:, 0], p[:, 1]
            area += 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        return area
