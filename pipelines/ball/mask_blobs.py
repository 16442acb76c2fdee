"""The blobs of a binary mask, measured for ODM's choice: each outer outline with its pixel count,
fill ratio, solidity and enclosing circle (`acd.blob_roundness`).

A mask of more than MAX_EDGES blob edges along its rows (thousands of specks or pinholes) is
measured the bounded way: its specks dropped before any outline is traced, its holes counted in
their blob's connected component and not traced, and only its MAX_MEASURED largest blobs
measured. Tracing and measuring 19,200 specks, or one blob's 34,000 pinholes, one by one cost
90-280 ms a frame (docs/RESULTS.md, session 25). Any other mask is measured as it always was.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.default import blob_outlines, blob_roundness, blob_shape

MAX_EDGES = 16_384  # blob edges along a mask's rows beyond which it is measured the bounded way
MAX_MEASURED = 256  # ... and of its blobs, the largest measured


@dataclass(frozen=True, slots=True)
class MeasuredBlob:
    contour: np.ndarray  # the outer outline (CHAIN_APPROX_NONE), mask pixels
    pixels: float
    fill: float
    solidity: float
    centre: tuple[float, float]  # the enclosing circle's
    radius: float


def measured_blobs(mask: np.ndarray, min_area_px: float) -> Iterator[MeasuredBlob]:
    """Each blob of at least `min_area_px` pixels, in outline order."""
    if not crowded(mask):
        for c, holes in blob_outlines(mask):
            pix, fill, solidity, centre, radius = blob_roundness(c, holes)
            if pix >= min_area_px:
                yield MeasuredBlob(c, pix, fill, solidity, centre, radius)
        return
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    pixels = stats[:, cv2.CC_STAT_AREA]
    kept = pixels >= min_area_px
    kept[0] = False  # the background
    if np.count_nonzero(kept) > MAX_MEASURED:  # 4,800 dots of a ball's size cost 110 ms
        largest = np.argsort(-np.where(kept, pixels, 0), kind="stable")[:MAX_MEASURED]
        kept[:] = False
        kept[largest] = True
    bounded = np.where(kept[labels], mask, np.uint8(0))
    # outer outlines only (a blob inside another's hole is not a candidate here)
    for c in cv2.findContours(bounded, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]:
        u0, v0 = c[0, 0]
        pix = float(pixels[labels[v0, u0]])
        yield MeasuredBlob(c, pix, *blob_shape(c, pix))


def crowded(mask: np.ndarray) -> bool:
    """Whether the mask has more blob edges along its rows than MAX_EDGES: thousands of specks
    or pinholes (one compare, under 0.1 ms a 640x480 frame; a ball and its neighbours have a
    few hundred)."""
    edges = cv2.compare(mask[:, 1:], mask[:, :-1], cv2.CMP_NE)
    return cv2.countNonZero(edges) > MAX_EDGES
