"""The default mode's colour evidence: the blob's contrast with a ring round it.

The ball is a compact colour region unlike its surroundings, while most false blobs are patches
of a larger surface or dark pixels whose hue is noise. The factor ``min(1, c / contrast_ref)``,
c the mean over a ring round the blob (out to its enclosing circle grown by half its radius) of
each ring pixel's 8-bit Lab distance to the blob's mean colour, multiplies the shape evidence.

The contrast costs a few array operations a blob, so blobs are scored by shape first and given
their contrast in decreasing order of that shape score (an upper bound, the factor being at most
1) until no unscored blob can beat the best scored one: the winner is the same as with every
blob scored (up to ``max_scored`` distinct blobs scored, a bound on the time).

Measured on the 75 RoboCup images (``tests/test_real_data.py``; tuned on the even-indexed ones,
checked on the odd ones and on ACD run on each of ball2.mp4's 24 labelled frames): contrast takes
the default from 25 to about 49 chosen in the ball box (literal: 12). Tried and not kept: the
distance between the blob's and the ring's *mean* colours (a grey mean of a mixed ring hid the
ball2 ball: 0/24 there), a chroma factor ``S V / 255`` (nothing on top of contrast on the RoboCup
images; it fails ball2's pale ball; kept off as ``chroma_ref = 0``), agreement of the same blob
across overlapping windows (-1), edge support of the outline (+1 at most), a circle fitted to
the outline off the image border for balls cut by it (-1 to -5: it raises false picks more).
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.config import AcdConfig
from tracklens.pipelines.ball.acd.result import Candidate


def colour_factor(chroma: float, contrast: float, config: AcdConfig) -> float:
    """``min(1, c / contrast_ref)`` (times ``min(1, chroma / chroma_ref)`` when that is on),
    raised to ``colour_power``."""
    factor = min(1.0, contrast / config.contrast_ref)
    if config.chroma_ref > 0.0:
        factor *= min(1.0, chroma / config.chroma_ref)
    return factor**config.colour_power


def blob_colour(
    c: Candidate,
    work_bgr: np.ndarray,
    hsv: np.ndarray,
    scale: float,
    ring_frac: float,
    with_chroma: bool,
) -> tuple[float, float]:
    """(mean chroma S V / 255 or nan without `with_chroma`, contrast) of one blob, on the work
    image.

    The contrast is the mean, over the ring's pixels, of their (8-bit) Lab distance to the blob's
    mean colour: unlike the distance between the two means it stays large when the surroundings
    are of several colours (a ball held in a hand against a wall, whose mean is a grey).

    The blob's pixels are its filled outline minus its holes (those of its window's mask); the
    ring is every pixel outside the filled outline and inside the blob's enclosing circle grown
    by max(2, ring_frac r). Means of a large blob are taken on every k-th row and column.
    """
    pts = c.contour  # still at the work scale here
    r = c.radius * scale  # enclosing radius to the pixels' outer edge, work px
    d = max(2.0, ring_frac * r)
    cu, cv_ = (c.centre[0] + 0.5) * scale - 0.5, (c.centre[1] + 0.5) * scale - 0.5
    hgt, wid = hsv.shape[:2]
    x0, y0 = max(0, math.floor(cu - r - d)), max(0, math.floor(cv_ - r - d))
    x1, y1 = min(wid, math.ceil(cu + r + d) + 1), min(hgt, math.ceil(cv_ + r + d) + 1)
    off = np.array([x0, y0], np.int32)
    filled = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.drawContours(filled, [pts - off], -1, 255, -1)
    blob = filled.copy() if c.holes else filled
    for hole in c.holes:
        cv2.drawContours(blob, [hole - off], -1, 0, -1)
        cv2.drawContours(blob, [hole - off], -1, 255, 1)  # a hole's outline is blob pixels
    ring = np.zeros_like(filled)
    cv2.circle(ring, (round(cu) - x0, round(cv_) - y0), round(r + d), 255, -1)
    cv2.subtract(ring, filled, dst=ring)
    k = max(1, round(r / 8))  # about 16 samples across
    if k > 1:
        blob, ring = np.ascontiguousarray(blob[::k, ::k]), np.ascontiguousarray(ring[::k, ::k])
        bgr = np.ascontiguousarray(work_bgr[y0:y1:k, x0:x1:k])
        sv = hsv[y0:y1:k, x0:x1:k]
    else:
        bgr, sv = work_bgr[y0:y1, x0:x1], hsv[y0:y1, x0:x1]
    if not blob.any():
        return 0.0, 0.0
    chroma = math.nan
    if with_chroma:
        s_ch = np.ascontiguousarray(sv[:, :, 1])
        chroma_img = cv2.multiply(s_ch, np.ascontiguousarray(sv[:, :, 2]), scale=1.0 / 255.0)
        chroma = cv2.mean(chroma_img, mask=blob)[0]
    if not ring.any():
        return chroma, 0.0
    lab = cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB)
    mb = np.array(cv2.mean(lab, mask=blob)[:3], np.float32)
    diff = lab[ring > 0].astype(np.float32) - mb
    return chroma, float(np.sqrt((diff * diff).sum(axis=1)).mean())


def colour_scored(
    candidates: list[Candidate],
    work_bgr: np.ndarray,
    hsv: np.ndarray,
    scale: float,
    config: AcdConfig,
) -> list[Candidate]:
    """The candidates that could win, with the colour factors in their scores.

    A candidate's shape score ``1 - e`` (e: roundness evidence times the size factor) bounds its
    final ``1 - e f`` from below, f <= 1, so candidates are scored best shape first until the
    next one's shape score is no better than the best final score so far, or `max_scored`
    distinct blobs have been scored (a bound on the time; the blobs left out are worse by shape
    than all those scored).
    """
    out: list[Candidate] = []
    cache: dict[tuple[int, ...], tuple[float, float]] = {}
    best = math.inf
    for c in sorted(candidates, key=lambda c: c.score):
        if c.score >= best or len(cache) >= config.max_scored:
            break
        x, y, w, h = cv2.boundingRect(c.contour)
        key = (x, y, w, h, len(c.contour), round(c.pixel_area))
        if key not in cache:  # overlapping windows often trace the same blob
            cache[key] = blob_colour(
                c, work_bgr, hsv, scale, config.ring_frac, config.chroma_ref > 0.0
            )
        chroma, contrast = cache[key]
        factor = colour_factor(chroma, contrast, config)
        score = 1.0 - (1.0 - c.score) * factor
        out.append(replace(c, score=score, chroma=chroma, contrast=contrast, colour_factor=factor))
        best = min(best, score)
    return out
