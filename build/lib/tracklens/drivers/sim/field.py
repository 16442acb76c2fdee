"""The RoboCup MSL field as a top-down texture (with mip levels), and its static 3D furniture.

Field frame: origin at the centre spot, X along the length (towards the +X goal), Y left, Z up.
Every non-ball surface except the carpet is near-neutral (HSV S < 40), so a colour detector
only has to reject the green carpet, the white lines/goals, the black robots and grey floor.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from .boxes import Box

# Field geometry (MSL rules, on an 18 x 12 m field), metres.
FIELD_LENGTH = 18.0
FIELD_WIDTH = 12.0
LINE_WIDTH = 0.125
CENTRE_CIRCLE_R = 2.0
PENALTY_AREA = (2.25, 6.5)  # depth, width
GOAL_AREA = (0.75, 3.5)
PENALTY_MARK = 3.0
CORNER_ARC_R = 0.75
GOAL_WIDTH = 2.0  # inside the posts
GOAL_HEIGHT = 1.0
GREEN_BORDER = 1.0  # carpet beyond the outer lines
FLOOR_BORDER = 1.5  # grey floor beyond the carpet, up to the boards

HALF_X = FIELD_LENGTH / 2 + GREEN_BORDER + FLOOR_BORDER  # texture extent
HALF_Y = FIELD_WIDTH / 2 + GREEN_BORDER + FLOOR_BORDER
TEXEL_M = 0.01  # level-0 texel size
MIP_LEVELS = 4  # 1, 2, 4, 8 cm

# Nominal colours (BGR) at light 1.0.
CARPET_HSV = (58, 165, 140)
LINE_BGR = (226, 230, 227)
FLOOR_BGR = (104, 106, 110)
BOARD_BGR = (70, 66, 64)
GOAL_BGR = (232, 233, 233)


def hsv_to_bgr(h: float, s: float, v: float) -> np.ndarray:
    px = np.array([[[h, s, v]]], np.uint8)
    return cv2.cvtColor(px, cv2.COLOR_HSV2BGR)[0, 0].astype(float)


@dataclass(frozen=True)
class FieldTexture:
    """Mip levels of the top-down texture; level L has texel size TEXEL_M * 2**L."""

    levels: tuple[np.ndarray, ...]
    x_min: float
    y_max: float
    floor_bgr: tuple[float, float, float]

    def field_from_texel(self, level: int) -> np.ndarray:
        """3x3: texel (col, row, 1) -> field (X, Y, 1); texel centres sit at integers."""
        s = TEXEL_M * 2**level
        return np.array(
            [[s, 0.0, self.x_min + 0.5 * s], [0.0, -s, self.y_max - 0.5 * s], [0.0, 0.0, 1.0]]
        )


def _line_segments() -> tuple[list[tuple[float, float, float, float]], list[tuple]]:
    """Straight segments (x0, y0, x1, y1) and arcs (cx, cy, r, a0_deg, a1_deg) of the markings."""
    hx, hy = FIELD_LENGTH / 2, FIELD_WIDTH / 2
    segs = [
        (-hx, -hy, hx, -hy),
        (hx, -hy, hx, hy),
        (hx, hy, -hx, hy),
        (-hx, hy, -hx, -hy),
        (0.0, -hy, 0.0, hy),
    ]
    for sign in (-1.0, 1.0):
        gx = sign * hx
        for depth, width in (PENALTY_AREA, GOAL_AREA):
            ix = gx - sign * depth
            segs += [
                (gx, -width / 2, ix, -width / 2),
                (ix, -width / 2, ix, width / 2),
                (ix, width / 2, gx, width / 2),
            ]
    arcs = [(0.0, 0.0, CENTRE_CIRCLE_R, 0.0, 360.0)]
    for cx, cy, a0 in ((hx, hy, 180), (hx, -hy, 90), (-hx, -hy, 0), (-hx, hy, 270)):
        arcs.append((cx, cy, CORNER_ARC_R, a0, a0 + 90))
    return segs, arcs


def _smooth_noise(rng: np.random.Generator, shape: tuple[int, int], cell: int) -> np.ndarray:
    """Zero-mean, unit-ish, spatially smooth noise (bilinear-upsampled random grid)."""
    small = rng.standard_normal((shape[0] // cell + 2, shape[1] // cell + 2)).astype(np.float32)
    # bilinear is what the simulator has always drawn (INTER_CUBIC once stood where cv2 takes
    # `dst`, so it was never used); bicubic would change every rendered field and RESULTS.md
    size = (small.shape[1] * cell, small.shape[0] * cell)
    big = cv2.resize(small, size, interpolation=cv2.INTER_LINEAR)
    return big[: shape[0], : shape[1]]


@functools.lru_cache(maxsize=1)
def field_texture() -> FieldTexture:
    """Build (once per process) the field texture: carpet with mottling and mowing stripes,
    anti-aliased white markings, grey floor beyond the carpet."""
    ss = 2  # draw at 0.5 cm, then area-downsample
    s = TEXEL_M / ss
    w, h = round(2 * HALF_X / TEXEL_M), round(2 * HALF_Y / TEXEL_M)
    W, H = w * ss, h * ss
    rng = np.random.default_rng(20240611)

    def to_px(x: float, y: float) -> tuple[float, float]:
        return (x + HALF_X) / s - 0.5, (HALF_Y - y) / s - 0.5

    # The carpet is a rectangle of texels; the lines are drawn at 2x and area-downsampled.
    gx0 = round((HALF_X - FIELD_LENGTH / 2 - GREEN_BORDER) / TEXEL_M)
    gy0 = round((HALF_Y - FIELD_WIDTH / 2 - GREEN_BORDER) / TEXEL_M)

    lines = np.zeros((H, W), np.uint8)
    shift = 4
    f = float(1 << shift)
    thick = round(LINE_WIDTH / s)
    segs, arcs = _line_segments()
    for x0, y0, x1, y1 in segs:
        p0 = to_px(x0, y0)
        p1 = to_px(x1, y1)
        cv2.line(
            lines,
            (round(p0[0] * f), round(p0[1] * f)),
            (round(p1[0] * f), round(p1[1] * f)),
            255,
            thick,
            cv2.LINE_AA,
            shift,
        )
    for cx, cy, r, a0, a1 in arcs:
        n = max(16, int(abs(a1 - a0) / 2))
        a = np.radians(np.linspace(a0, a1, n))
        pts = np.array([to_px(cx + r * np.cos(t), cy + r * np.sin(t)) for t in a])
        cv2.polylines(
            lines, [np.round(pts * f).astype(np.int32)], False, 255, thick, cv2.LINE_AA, shift
        )
    for sign in (-1.0, 1.0):  # penalty marks and centre spot
        for mx in (sign * (FIELD_LENGTH / 2 - PENALTY_MARK), 0.0):
            p = to_px(mx, 0.0)
            cv2.circle(
                lines,
                (round(p[0] * f), round(p[1] * f)),
                round(0.075 / s * f),
                255,
                -1,
                cv2.LINE_AA,
                shift,
            )
    line_a = cv2.resize(lines, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0

    # Carpet shading: low-frequency mottling, fine fibre noise, 1.5 m mowing stripes along Y.
    mottle = _smooth_noise(rng, (h, w), 60)
    mottle *= 0.05
    mottle += 0.025 * _smooth_noise(rng, (h, w), 8)
    xs = (np.arange(w) + 0.5) * TEXEL_M - HALF_X
    stripes = 0.035 * np.sign(np.sin(np.pi * xs / 1.5)).astype(np.float32)
    shade = mottle + stripes[None, :]
    shade += 1.0
    green = hsv_to_bgr(*CARPET_HSV)
    floor = np.array(FLOOR_BGR, np.float32)
    floor_shade = 0.03 * _smooth_noise(rng, (h, w), 40) + 1.0
    tex = np.empty((h, w, 3), np.float32)
    for ch in range(3):
        np.multiply(floor_shade, floor[ch], out=tex[..., ch])
        gsl = (slice(gy0, h - gy0), slice(gx0, w - gx0), ch)
        np.multiply(shade[gsl[:2]], green[ch], out=tex[gsl])
    # white markings, blended only where they are (a few % of the texels)
    iy, ix = np.nonzero(line_a > 0)
    a = line_a[iy, ix][:, None]
    line_col = np.array(LINE_BGR, np.float32)[None, :] * (1.0 + 0.3 * mottle[iy, ix])[:, None]
    tex[iy, ix] = tex[iy, ix] * (1 - a) + line_col * a
    level0 = cv2.convertScaleAbs(tex)  # rounds and saturates to uint8 (tex >= 0)
    levels = [level0]
    for _ in range(1, MIP_LEVELS):
        prev = levels[-1]
        levels.append(
            cv2.resize(prev, (prev.shape[1] // 2, prev.shape[0] // 2), interpolation=cv2.INTER_AREA)
        )
    return FieldTexture(
        tuple(levels), -HALF_X, HALF_Y, (float(floor[0]), float(floor[1]), float(floor[2]))
    )


@functools.lru_cache(maxsize=1)
def static_boxes() -> tuple[Box, ...]:
    """Goals (white posts and crossbars) and the perimeter boards (dark grey), as boxes."""
    out: list[Box] = []
    post = 0.125
    hx = FIELD_LENGTH / 2
    for sign in (-1.0, 1.0):
        x = sign * (hx + post / 2)
        for side in (-1.0, 1.0):
            out.append(
                Box(
                    x,
                    side * (GOAL_WIDTH / 2 + post / 2),
                    0.0,
                    post,
                    post,
                    GOAL_HEIGHT,
                    bgr=GOAL_BGR,
                )
            )
        out.append(
            Box(x, 0.0, 0.0, post, GOAL_WIDTH + 2 * post, post, z0=GOAL_HEIGHT - post, bgr=GOAL_BGR)
        )
        # back of the goal: a dark net frame, 0.6 m deep
        net = (60.0, 60.0, 60.0)
        out.append(Box(sign * (hx + 0.6), 0.0, 0.0, 0.04, GOAL_WIDTH, GOAL_HEIGHT, bgr=net))
    bx, by, t, hgt = HALF_X, HALF_Y, 0.1, 0.9
    out += [
        Box(bx + t / 2, 0.0, 0.0, t, 2 * by + 2 * t, hgt, bgr=BOARD_BGR),
        Box(-bx - t / 2, 0.0, 0.0, t, 2 * by + 2 * t, hgt, bgr=BOARD_BGR),
        Box(0.0, by + t / 2, 0.0, 2 * bx, t, hgt, bgr=BOARD_BGR),
        Box(0.0, -by - t / 2, 0.0, 2 * bx, t, hgt, bgr=BOARD_BGR),
    ]
    return tuple(out)
