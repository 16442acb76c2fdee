"""Region growing on the H-I plane, paper 2 section 2.2.1 (and 2.2.2 for the merge window).

From a seed pixel, the region grows over 4-connected neighbours whose hue (circular) and
intensity lie within +-20 of the seed colour's. Implementation, the same region without a
Python BFS: threshold the H-I box around the seed colour (one `cv2.inRange` on the packed H, S, I
planes, two when the hue window wraps at 0/360), then keep the 4-connected component of that
mask holding the seed pixel (`cv2.floodFill` on the mask). A pixel is in a 4-connected
region grown from the seed exactly when it is in the box and joined to the seed by a 4-path of
in-box pixels, which is that component.

The seed *colour* (`Seed`): with a known colour the centre of its H and I ranges (the paper:
the T-shirt's (310, 340) and (125, 145) give 325 and 135); with an unknown one what
motion.py learned. The merge window is +-20 about it, widened to the half range when a known
range is wider (so a known colour's whole range always merges; the paper's figure 3 merges
"the former area", narrower than +-20 in its example).

The seed *pixel*: a pixel of the colour's ranges whose 8 neighbours are also in them (the
paper's "8-connected neighbours" seed criterion of 2.2.2, which drops lone noise pixels),
the one nearest the last centroid when there is one, else the one nearest the centre of the
largest such patch (first acquisition: a small distractor of the same colour loses to the
target).

Departure: pixels with saturation under `min_saturation` never merge. Grey has no hue (OpenCV
reports 0, red); without this a red target's region leaks into every grey wall of similar
intensity. 0 gives the paper's pure H-I plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from tracklens.pipelines.follow.hsi import HUE_STEP_DEG, HUE_UNITS, HsiImage
from tracklens.pipelines.follow.result import Seed
from tracklens.pipelines.ranges import ranged

_KERNEL_3x3 = np.ones((3, 3), np.uint8)


@dataclass(frozen=True)
class ColourModel:
    """What the region grows from: the seed colour and the ranges a seed pixel must lie in."""

    seed: Seed
    hue_range_deg: tuple[float, float]  # (low, high) counter-clockwise; (350, 10) wraps
    intensity_range: tuple[float, float]

    @classmethod
    def from_ranges(
        cls, hue_range_deg: tuple[float, float], intensity_range: tuple[float, float]
    ) -> ColourModel:
        lo, hi = hue_range_deg
        span = (hi - lo) % 360.0
        centre = (lo + span / 2.0) % 360.0
        return cls(
            Seed(centre, (intensity_range[0] + intensity_range[1]) / 2.0),
            (lo % 360.0, hi % 360.0),
            (float(intensity_range[0]), float(intensity_range[1])),
        )

    @classmethod
    def around(
        cls, seed: Seed, hue_tolerance_deg: float, intensity_tolerance: float
    ) -> ColourModel:
        """An unknown colour once learned: its ranges are the merge window about the seed."""
        return cls(
            seed,
            (
                (seed.hue_deg - hue_tolerance_deg) % 360.0,
                (seed.hue_deg + hue_tolerance_deg) % 360.0,
            ),
            (seed.intensity - intensity_tolerance, seed.intensity + intensity_tolerance),
        )

    @property
    def hue_half_width_deg(self) -> float:
        return ((self.hue_range_deg[1] - self.hue_range_deg[0]) % 360.0) / 2.0

    @property
    def intensity_half_width(self) -> float:
        return (self.intensity_range[1] - self.intensity_range[0]) / 2.0


@dataclass(frozen=True)
class GrowConfig:
    # the paper's +-20 about the seed's hue (circular)
    hue_tolerance_deg: float = ranged(20.0, gt=0, le=180)
    intensity_tolerance: float = ranged(20.0, gt=0, le=255)  # ... and intensity
    # HSV S 0..255 below which a pixel has no hue (0: paper-literal)
    min_saturation: int = ranged(40, ge=0, le=255)
    min_pixels: int = 30  # a smaller region is not a target


@dataclass(frozen=True)
class Region:
    mask: np.ndarray = field(repr=False)  # bool HxW
    centroid: tuple[float, float]  # mass centre (u, v), px
    pixels: int
    seed_px: tuple[int, int]  # (u, v)
    bbox: tuple[int, int, int, int]  # x, y, w, h


def box_mask(
    hsi: HsiImage,
    hue_centre_deg: float,
    hue_half_deg: float,
    intensity_lo: float,
    intensity_hi: float,
    min_saturation: int,
) -> np.ndarray:
    """uint8 0/255: the pixels within +-hue_half_deg (circular) and [intensity_lo, intensity_hi]."""
    i_lo = max(0, math.ceil(intensity_lo - 1e-9))
    i_hi = min(255, math.floor(intensity_hi + 1e-9))
    s_lo = max(0, min(255, int(min_saturation)))
    if i_lo > i_hi:
        return np.zeros(hsi.shape, np.uint8)
    if hue_half_deg >= 180.0:
        return cv2.inRange(hsi.planes, (0, s_lo, i_lo), (255, 255, i_hi))
    # Stored hues are multiples of HUE_STEP_DEG: unit k is in when |2k - centre| <= half.
    lo = math.ceil((hue_centre_deg - hue_half_deg) / HUE_STEP_DEG - 1e-9)
    hi = math.floor((hue_centre_deg + hue_half_deg) / HUE_STEP_DEG + 1e-9)
    if hi - lo + 1 >= HUE_UNITS:
        return cv2.inRange(hsi.planes, (0, s_lo, i_lo), (255, 255, i_hi))
    lo %= HUE_UNITS
    hi %= HUE_UNITS
    if lo <= hi:
        return cv2.inRange(hsi.planes, (lo, s_lo, i_lo), (hi, 255, i_hi))
    a = cv2.inRange(hsi.planes, (lo, s_lo, i_lo), (HUE_UNITS - 1, 255, i_hi))
    b = cv2.inRange(hsi.planes, (0, s_lo, i_lo), (hi, 255, i_hi))
    return cv2.bitwise_or(a, b)


def merge_window(model: ColourModel, config: GrowConfig) -> tuple[float, float]:
    """The +-hue and +-intensity the region merges: the paper's 20, or a wider known range."""
    return (
        max(config.hue_tolerance_deg, model.hue_half_width_deg),
        max(config.intensity_tolerance, model.intensity_half_width),
    )


def grow_region(
    hsi: HsiImage, seed_px: tuple[int, int], model: ColourModel, config: GrowConfig
) -> Region | None:
    """The 4-connected region of the seed colour's merge window holding seed_px; None when the
    seed pixel itself is out of the window or the region is smaller than `min_pixels`."""
    hue_half, int_half = merge_window(model, config)
    mask = box_mask(
        hsi,
        model.seed.hue_deg,
        hue_half,
        model.seed.intensity - int_half,
        model.seed.intensity + int_half,
        config.min_saturation,
    )
    u, v = int(seed_px[0]), int(seed_px[1])
    if not (0 <= v < mask.shape[0] and 0 <= u < mask.shape[1]) or mask[v, u] == 0:
        return None
    area, _, _, rect = cv2.floodFill(mask, None, (u, v), 128, 0, 0, 4)
    if area < config.min_pixels:
        return None
    x, y, w, h = rect
    region = mask == 128
    m = cv2.moments(region[y : y + h, x : x + w].view(np.uint8), True)
    centroid = (x + m["m10"] / m["m00"], y + m["m01"] / m["m00"])
    return Region(region, centroid, int(area), (u, v), (x, y, w, h))


def seed_candidates(hsi: HsiImage, model: ColourModel, min_saturation: int) -> np.ndarray:
    """uint8 0/255: pixels in the colour's ranges whose 8 neighbours are in them too."""
    lo, hi = model.hue_range_deg
    half = ((hi - lo) % 360.0) / 2.0
    inside = box_mask(
        hsi, (lo + half) % 360.0, half, *model.intensity_range, min_saturation=min_saturation
    )
    return cv2.erode(inside, _KERNEL_3x3, borderType=cv2.BORDER_CONSTANT, borderValue=0)


def find_seed_pixel(
    hsi: HsiImage,
    model: ColourModel,
    min_saturation: int,
    near: tuple[float, float] | None = None,
) -> tuple[int, int] | None:
    """The seed pixel (u, v) of the colour, nearest `near` (the last centroid) when given."""
    cand = seed_candidates(hsi, model, min_saturation)
    if near is not None:
        u, v = round(near[0]), round(near[1])
        if 0 <= v < cand.shape[0] and 0 <= u < cand.shape[1] and cand[v, u]:
            return u, v
        pts = cv2.findNonZero(cand)
        if pts is None:
            return None
        pts = pts.reshape(-1, 2)
        d2 = (pts[:, 0] - near[0]) ** 2 + (pts[:, 1] - near[1]) ** 2
        k = int(np.argmin(d2))
        return int(pts[k, 0]), int(pts[k, 1])
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(cand, connectivity=8)
    if n <= 1:
        return None
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y, w, h = (int(t) for t in stats[best, :4])
    ys, xs = np.nonzero(labels[y : y + h, x : x + w] == best)
    cu, cv = centroids[best]
    k = int(np.argmin((xs + x - cu) ** 2 + (ys + y - cv) ** 2))
    return int(xs[k] + x), int(ys[k] + y)
