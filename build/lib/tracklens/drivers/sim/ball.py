"""The ball, rendered exactly: per-pixel ray-sphere tests in a small ROI, supersampled.

Also the ball's exact image geometry (projected centre, silhouette ellipse, visible fraction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .boxes import Box
from .camera import CameraPose

# Shading = AMBIENT + SKY * (1 + n_z) / 2 + KEY * max(0, n . L), albedo-scaled, plus a small
# white specular highlight: a bright top/lit side and a darker underside.
AMBIENT = 0.25
SKY = 0.35
KEY = 0.45
SPECULAR = 0.25
SHININESS = 30.0


@dataclass(frozen=True)
class BallPatch:
    """The rendered ball over an in-image ROI: rows y0:y1, cols x0:x1."""

    x0: int
    y0: int
    alpha: np.ndarray  # (h, w) float32 coverage of visible ball, 0..1
    premult: np.ndarray  # (h, w, 3) float32 colour * coverage (BGR, 0..255 at light 1)


@dataclass(frozen=True)
class BallView:
    """Exact image geometry of the ball for one camera pose."""

    u: float
    v: float
    radius_px: float
    visible_fraction: float
    patch: BallPatch | None


def silhouette_axes(pc: np.ndarray, radius: float, f: float) -> tuple[float, float]:
    """Semi-axes (radial, tangential) in pixels of a sphere's silhouette ellipse (fx == fy)."""
    D = float(np.linalg.norm(pc))
    alpha = math.asin(min(1.0, radius / D))
    phi = math.acos(max(-1.0, min(1.0, pc[2] / D)))
    a = 0.5 * f * (math.tan(phi + alpha) - math.tan(phi - alpha))
    b = f * math.sin(alpha) / math.sqrt(max(1e-12, math.cos(phi) ** 2 - math.sin(alpha) ** 2))
    return a, b


def _tangent_extent(p: float, z: float, r: float) -> tuple[float, float]:
    """Slopes k = x/z of the two planes through the optical centre tangent to the sphere."""
    A = z * z - r * r
    B = p * z
    C = p * p - r * r
    disc = math.sqrt(max(0.0, B * B - A * C))
    return (B - disc) / A, (B + disc) / A


def render_ball(
    pose: CameraPose,
    centre: np.ndarray,
    radius: float,
    base_bgr: np.ndarray,
    light_dir: np.ndarray,
    occluders: list[tuple[Box, tuple[float, float, float, float] | None]],
    *,
    shade: bool = True,
) -> BallView:
    """Ray-trace the ball in its ROI. ``occluders`` pairs boxes with the pixel bboxes of their
    drawn faces. With shade=False only the coverage is computed (for ground truth)."""
    cam = pose.camera
    pc = pose.to_optical(centre[None])[0]
    if pc[2] <= 0:
        return BallView(math.nan, math.nan, 0.0, 0.0, None)
    u = float(cam.fx * pc[0] / pc[2] + cam.cx)
    v = float(cam.fy * pc[1] / pc[2] + cam.cy)
    if pc[2] <= radius * 1.02:  # straddles the image plane: not a proper silhouette
        return BallView(u, v, 0.0, 0.0, None)
    a, b = silhouette_axes(pc, radius, cam.fx)
    r_px = math.sqrt(a * b)
    kx = _tangent_extent(pc[0], pc[2], radius)
    ky = _tangent_extent(pc[1], pc[2], radius)
    x0 = math.floor(cam.fx * kx[0] + cam.cx - 0.5)
    x1 = math.ceil(cam.fx * kx[1] + cam.cx + 0.5) + 1
    y0 = math.floor(cam.fy * ky[0] + cam.cy - 0.5)
    y1 = math.ceil(cam.fy * ky[1] + cam.cy + 0.5) + 1
    if x1 <= 0 or y1 <= 0 or x0 >= cam.width or y0 >= cam.height:
        return BallView(u, v, r_px, 0.0, None)
    ss = 4 if r_px < 8 else (3 if r_px < 20 else 2)
    offs = (np.arange(ss) + 0.5) / ss - 0.5
    au = (((np.arange(x0, x1)[:, None] + offs[None, :]).ravel() - cam.cx) / cam.fx)[None, :]
    av = (((np.arange(y0, y1)[:, None] + offs[None, :]).ravel() - cam.cy) / cam.fy)[:, None]
    # Rays d = au * R[0] + av * R[1] + R[2] (field frame, |d|^2 = au^2 + av^2 + 1): every
    # quantity of the ray-sphere test and of the shading is separable in (au, av).
    R = pose.R
    m = pose.C - centre
    Rm = R @ m
    bq = au * Rm[0] + av * Rm[1] + Rm[2]
    aq = au * au + av * av + 1.0
    disc = bq * bq - aq * (m @ m - radius * radius)
    hit = disc >= 0
    total = int(hit.sum())
    if total == 0:
        return BallView(u, v, r_px, 0.0, None)
    sq = np.sqrt(np.maximum(disc, 0.0))
    t = np.where(hit, (-bq - sq) / aq, np.inf)
    vis = hit
    for box, bbox in occluders:
        if (
            bbox is None
            or bbox[2] < x0 - 1
            or bbox[0] > x1 + 1
            or bbox[3] < y0 - 1
            or bbox[1] > y1 + 1
        ):
            continue
        iy, ix = np.nonzero(vis)
        if iy.size == 0:
            break
        d = au[0, ix, None] * R[0] + av[iy, 0, None] * R[1] + R[2]
        blocked = box.ray_hits(pose.C, d) < t[iy, ix]
        if blocked.any():
            vis = vis.copy() if vis is hit else vis
            vis[iy[blocked], ix[blocked]] = False
    # Clip to the image: samples of pixels outside it are not visible.
    cx0, cy0 = max(x0, 0), max(y0, 0)
    cx1, cy1 = min(x1, cam.width), min(y1, cam.height)
    rows = slice((cy0 - y0) * ss, (cy1 - y0) * ss)
    cols = slice((cx0 - x0) * ss, (cx1 - x0) * ss)
    sub = vis[rows, cols]
    visible = int(sub.sum())
    frac = visible / total
    if visible == 0:
        return BallView(u, v, r_px, 0.0, None)
    h, w = cy1 - cy0, cx1 - cx0
    alpha = sub.reshape(h, ss, w, ss).mean(axis=(1, 3), dtype=np.float32)
    premult = np.zeros((h, w, 3), np.float32)
    if shade:
        RL = R @ light_dir
        dL = au[:, cols] * RL[0] + av[rows] * RL[1] + RL[2]
        dz = au[:, cols] * R[0, 2] + av[rows] * R[1, 2] + R[2, 2]
        ts, aqs, sqs = t[rows, cols], aq[rows, cols], sq[rows, cols]
        n_l = np.where(sub, (m @ light_dir + ts * dL) / radius, 0.0)
        n_z = np.where(sub, (m[2] + ts * dz) / radius, 0.0)
        n_view = sqs / (radius * np.sqrt(aqs))
        half_norm = np.sqrt(np.maximum(2.0 - 2.0 * dL / np.sqrt(aqs), 1e-9))
        n_h = np.maximum((n_l + n_view) / half_norm, 0.0)
        diff = AMBIENT + SKY * 0.5 * (1.0 + n_z) + KEY * np.maximum(n_l, 0.0)
        spec = (255.0 * SPECULAR) * n_h**SHININESS
        cov = sub.astype(np.float32)
        diff_px = (diff * cov).reshape(h, ss, w, ss).mean(axis=(1, 3))
        spec_px = (spec * cov).reshape(h, ss, w, ss).mean(axis=(1, 3))
        premult = (diff_px[..., None] * base_bgr[None, None, :] + spec_px[..., None]).astype(
            np.float32
        )
    return BallView(u, v, r_px, frac, BallPatch(cx0, cy0, alpha, premult))
