"""What the learned scorer sees of a candidate: a square patch of the image round its enclosing
circle, with the blob's own pixels as a fourth channel and its size against the image's height
as a fifth (constant) one.

The patch spans ``context`` times the circle's diameter, so the ring round the blob (the field,
the wall, the hand) is in it: a ball is a round blob unlike its surroundings, with a shaded rim.
Colour is in the patch, but training rotates every patch's hue (`app.eval.ballness_train`), so
the scorer learns shape, shading and texture, not which colour the ball was on the training days.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.result import Candidate

PATCH_CHANNELS = 5  # B, G, R, blob mask, relative size


def relative_size(radius: float, image_height: int) -> float:
    """The fifth channel: ln(r / image height), scaled to about -1..1 over the sizes a ball has
    (a RoboCup ball far off is 3 px of 800, a ball held before a camera a fifth of the height)."""
    return (math.log(max(radius, 0.5) / image_height) + 4.0) / 2.0


def candidate_patch(
    image_bgr: np.ndarray,
    centre: tuple[float, float],
    radius: float,
    contour: np.ndarray | None,
    size: int,
    context: float,
) -> np.ndarray:
    """(5, size, size) float32: BGR in [-0.5, 0.5], the blob mask in {0, 1}, `relative_size`.

    `contour` is the blob's outline in full-resolution pixels (None: the mask is the circle).
    Outside the image the patch repeats the border pixels (and the mask is 0 there).
    """
    half = max(6.0, context * radius)
    u, v = centre
    # The affine map from the patch's pixel grid to the image's: patch pixel (i + 0.5) covers
    # image x = u - half + (i + 0.5) * 2 half / size.
    k = 2.0 * half / size
    to_image = np.array([[k, 0.0, u - half + 0.5 * k - 0.5], [0.0, k, v - half + 0.5 * k - 0.5]])
    to_patch = cv2.invertAffineTransform(to_image)
    flags = cv2.INTER_AREA if k > 1.0 else cv2.INTER_LINEAR
    patch = cv2.warpAffine(
        image_bgr, to_patch, (size, size), flags=flags, borderMode=cv2.BORDER_REPLICATE
    )
    mask = np.zeros((size, size), np.float32)
    if contour is not None and len(contour) >= 3:
        pts = cv2.transform(contour.reshape(-1, 1, 2).astype(np.float32), to_patch)
        cv2.fillPoly(mask, [np.rint(pts).astype(np.int32)], 1.0)
    else:
        c = (size - 1) / 2.0
        cv2.circle(mask, (round(c), round(c)), max(1, round(radius / k)), 1.0, -1)
    out = np.empty((PATCH_CHANNELS, size, size), np.float32)
    out[:3] = patch.transpose(2, 0, 1) / 255.0 - 0.5
    out[3] = mask
    out[4] = relative_size(radius, image_bgr.shape[0])
    return out


def candidate_patches(
    image_bgr: np.ndarray, candidates: Sequence[Candidate], size: int, context: float
) -> np.ndarray:
    """(N, 5, size, size) float32: `candidate_patch` of each candidate (contours full-res)."""
    out = np.empty((len(candidates), PATCH_CHANNELS, size, size), np.float32)
    for i, c in enumerate(candidates):
        out[i] = candidate_patch(image_bgr, c.centre, c.radius, c.contour, size, context)
    return out
