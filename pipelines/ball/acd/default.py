"""The default mode's shape score of each blob: roundness, its evidence, the size prior.

Where the real images showed the paper's rule fails (``/work/shared/data/robocup_ml``, see
``tests/test_real_data.py``):

- the blob's *pixel* area (holes subtracted, pixel-edge corrected) instead of the contour's
  polygon area: a ring (halo round a lamp) or a plate with a digit cut out is not a disk;
- roundness = fill ratio A / (pi r^2) times solidity (A / convex hull area);
- evidence: a blob of a dozen pixels is round whatever it is, so roundness is shrunk towards an
  uninformative prior by a pseudo-area, ``(A q + A0 q0) / (A + A0)``;
- with a camera and the ball radius, the ball's expected image radius at that pixel from the
  ground-plane geometry (`PinholeCamera.ball_axes_px`): a log-normal factor on r / r_expected.

The score is ``1 - evidence x size factor``, lower is better; `contrast.py` multiplies the
colour factor in.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.config import AcdConfig
from tracklens.pipelines.ball.acd.hues import HueInterval
from tracklens.pipelines.ball.acd.literal import relative_error
from tracklens.pipelines.ball.acd.result import Candidate
from tracklens.pipelines.ball.ground_plane import PinholeCamera


def blob_outlines(mask: np.ndarray) -> Iterator[tuple[np.ndarray, list[np.ndarray]]]:
    """Each blob of a 0/255 mask: its outer outline (CHAIN_APPROX_NONE) and its holes'."""
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return
    hier = hierarchy[0]
    holes: dict[int, list[np.ndarray]] = {}
    for k, h in enumerate(hier):
        if h[3] >= 0:
            holes.setdefault(int(h[3]), []).append(contours[k])
    for k, c in enumerate(contours):
        if hier[k][3] < 0:
            yield c, holes.get(k, [])


def blob_roundness(
    contour: np.ndarray, holes: Sequence[np.ndarray] = ()
) -> tuple[float, float, float, tuple[float, float], float]:
    """(pixel area, fill ratio, solidity, circle centre, circle radius) of one blob.

    `contour` is a CHAIN_APPROX_NONE outline (its points are the boundary pixels) and `holes`
    the outlines of its holes. Pick's theorem turns polygon areas into pixel counts: the blob
    has A + B/2 + 1 pixels, a hole A - B/2 + 1, where B is the outline's pixel count. The
    enclosing circle's radius is taken to the pixels' outer edge (+1/2), so a digital disk has a
    fill ratio near 1 at any size instead of the polygon's bias against small blobs.
    """
    pix = cv2.contourArea(contour) + len(contour) / 2.0 + 1.0
    for h in holes:
        pix -= max(0.0, cv2.contourArea(h) - len(h) / 2.0 + 1.0)
    pix = max(pix, 1.0)
    return (pix, *blob_shape(contour, pix))


def blob_shape(contour: np.ndarray, pix: float) -> tuple[float, float, tuple[float, float], float]:
    """(fill ratio, solidity, circle centre, circle radius) of a blob of `pix` pixels whose
    outline is `contour` (see `blob_roundness`)."""
    (x, y), r = cv2.minEnclosingCircle(contour)
    fill = min(1.0, pix / (math.pi * (r + 0.5) ** 2))
    hull = cv2.convexHull(contour)
    hull_pix = cv2.contourArea(hull) + cv2.arcLength(hull, True) / 2.0 + 1.0
    solidity = min(1.0, pix / hull_pix)
    return fill, solidity, (x, y), r


def roundness_evidence(area: float, roundness: float, config: AcdConfig) -> float:
    """Roundness q of a blob of `area` A shrunk towards the prior q0: (A q + A0 q0) / (A + A0)."""
    a0, q0 = config.evidence_area_px, config.prior_roundness
    return (area * roundness + a0 * q0) / (area + a0)


def size_factor(radius: float, expected: float | None, config: AcdConfig) -> float:
    """The log-normal factor on r / r_expected, never under ``radius_floor`` (the floor itself
    where the ground plane gives no expected radius)."""
    if expected is None or expected <= 0.0:
        return config.radius_floor
    z = math.log(radius / expected) / config.radius_log_sigma
    return max(config.radius_floor, math.exp(-0.5 * z * z))


def default_candidates(
    mask: np.ndarray,
    iv: HueInterval,
    config: AcdConfig,
    scale: float,
    camera: PinholeCamera | None,
    ball_radius_m: float | None,
) -> list[Candidate]:
    """Every blob of one window's mask with its shape score (contours kept at the work scale)."""
    s2 = scale * scale
    min_work = config.min_area_px * s2
    out = []
    for c, holes in blob_outlines(mask):
        # Quick reject before the hull: the pixel count can only shrink by the holes.
        if len(c) < 4 or cv2.contourArea(c) + len(c) / 2.0 + 1.0 < min_work:
            continue
        pix, fill, solidity, (x, y), r = blob_roundness(c, holes)
        if pix < min_work:
            continue
        area = pix / s2
        u, v = (x + 0.5) / scale - 0.5, (y + 0.5) / scale - 0.5
        radius = (r + 0.5) / scale  # to the outer edge of the pixels
        poly_area = cv2.contourArea(c) / s2
        rel = relative_error(radius, poly_area) if poly_area > 0 else math.inf
        evidence = roundness_evidence(area, fill * solidity, config)
        expected = None
        factor = 1.0
        if camera is not None and ball_radius_m is not None:
            axes = camera.ball_axes_px(u, v, ball_radius_m)
            # The enclosing circle of the ball's ellipse has its semi-major axis as radius.
            expected = None if axes is None else axes[0]
            factor = size_factor(radius, expected, config)
        score = 1.0 - evidence * factor
        out.append(
            Candidate(
                iv,
                c.reshape(-1, 2),
                (u, v),
                radius,
                area,
                rel,
                score,
                pixel_area=area,
                fill_ratio=fill,
                solidity=solidity,
                expected_radius_px=expected,
                holes=tuple(h.reshape(-1, 2) for h in holes),
            )
        )
    return out
