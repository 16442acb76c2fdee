"""The floor: a periodic top-down texture of vinyl tiles (4 m period, 1 cm texels, mip levels),
warped into the image by the camera's ground homography with wrap-around borders."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import CameraPose
from .colours import FLOOR

PERIOD_M = 4.0
TEXEL_M = 0.01
TILE_M = 0.5
MIP_LEVELS = 5  # 1, 2, 4, 8, 16 cm


@dataclass(frozen=True)
class FloorTexture:
    levels: tuple[np.ndarray, ...]
    mean_bgr: tuple[float, float, float]

    def world_from_texel(self, level: int) -> np.ndarray:
        """3x3: texel (col, row, 1) -> world (x, y, 1); texel centres at integers; the texture
        repeats every PERIOD_M, so any world point maps to some (wrapped) texel."""
        s = TEXEL_M * 2**level
        return np.array([[s, 0.0, 0.5 * s], [0.0, -s, -0.5 * s], [0.0, 0.0, 1.0]])


def _periodic_noise(rng: np.random.Generator, n: int, cells: int) -> np.ndarray:
    """Smooth zero-mean noise on an n x n torus (``cells`` random values per period)."""
    small = rng.standard_normal((cells, cells)).astype(np.float32)
    big = cv2.resize(np.tile(small, (3, 3)), (3 * n, 3 * n), interpolation=cv2.INTER_CUBIC)
    return big[n : 2 * n, n : 2 * n]


@functools.lru_cache(maxsize=1)
def floor_texture() -> FloorTexture:
    n = round(PERIOD_M / TEXEL_M)
    tiles = round(PERIOD_M / TILE_M)
    rng = np.random.default_rng(77)
    tone = 1.0 + 0.035 * rng.standard_normal((tiles, tiles)).astype(np.float32)
    shade = np.kron(tone, np.ones((n // tiles, n // tiles), np.float32))
    shade += 0.04 * _periodic_noise(rng, n, 40) + 0.02 * _periodic_noise(rng, n, 200)
    # grout lines (3 cm wide in texels of 1 cm: one darker texel row/column, one half-dark)
    k = np.arange(n) % (n // tiles)
    grout = np.where(k == 0, 0.72, np.where((k == 1) | (k == n // tiles - 1), 0.92, 1.0))
    shade *= grout[:, None].astype(np.float32)
    shade *= grout[None, :].astype(np.float32)
    speck = rng.random((n, n)) < 0.01
    shade[speck] *= 0.8
    tex = np.clip(shade[..., None] * np.array(FLOOR, np.float32), 0, 255).astype(np.uint8)
    levels = [tex]
    for _ in range(1, MIP_LEVELS):
        p = levels[-1]
        levels.append(
            cv2.resize(p, (p.shape[1] // 2, p.shape[0] // 2), interpolation=cv2.INTER_AREA)
        )
    mean = tuple(float(c) for c in tex.reshape(-1, 3).mean(axis=0))
    return FloorTexture(tuple(levels), mean)  # type: ignore[arg-type]


def horizon_row(pose: CameraPose) -> float:
    """The image row of the horizon (the camera has no roll): rows below it see the floor."""
    cam = pose.camera
    fz = pose.R[2, 2]  # z component (world up) of the optical axis = sin(tilt)
    tilt = math.asin(max(-1.0, min(1.0, fz)))
    return cam.cy + cam.fy * math.tan(tilt)


def floor_bands(pose: CameraPose, row0: int) -> list[tuple[int, int, int]]:
    """(r0, r1, level) bands from row0 down: the mip level whose texel best matches each row's
    floor footprint along the centre column."""
    cam = pose.camera
    Hinv = np.linalg.inv(pose.ground_homography())
    v = np.arange(row0, cam.height, dtype=float)
    if len(v) == 0:
        return []

    def ground(u: float, vv: np.ndarray) -> np.ndarray:
        p = np.column_stack([np.full_like(vv, u), vv, np.ones_like(vv)]) @ Hinv.T
        return p[:, :2] / p[:, 2:3]

    fv = np.linalg.norm(ground(cam.cx, v + 0.5) - ground(cam.cx, v - 0.5), axis=1)
    fu = np.linalg.norm(ground(cam.cx + 0.5, v) - ground(cam.cx - 0.5, v), axis=1)
    fp = np.sqrt(fv * fu)
    fp = np.where(np.isfinite(fp), fp, 1.0)
    levels = np.clip(np.floor(np.log2(np.maximum(fp, 1e-6) / TEXEL_M) + 0.3), 0, MIP_LEVELS - 1)
    bands = []
    start = 0
    for r in range(1, len(v) + 1):
        if r == len(v) or levels[r] != levels[start]:
            bands.append((row0 + start, row0 + r, int(levels[start])))
            start = r
    return bands


def draw_floor(img: np.ndarray, pose: CameraPose, tex: FloorTexture) -> int:
    """Warp the floor into the rows below the horizon; returns the first floor row."""
    cam = pose.camera
    row0 = max(0, math.floor(horizon_row(pose)) + 2)
    if row0 >= cam.height:
        return cam.height
    Hg = pose.ground_homography()
    for r0, r1, level in floor_bands(pose, row0):
        T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -r0], [0.0, 0.0, 1.0]])
        M = T @ Hg @ tex.world_from_texel(level)
        cv2.warpPerspective(
            tex.levels[level],
            M,
            (cam.width, r1 - r0),
            dst=img[r0:r1],
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_WRAP,
        )
    return row0
