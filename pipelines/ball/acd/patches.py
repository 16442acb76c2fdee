"""What the learned scorer sees of a candidate: a square patch of the image round its enclosing
circle, its size against the image's height as a fourth (constant) channel, and as a fifth the
patch's pixels of the known background colours (`background.py`: the field, white lines and
walls).

The patch spans ``context`` times the circle's diameter, so the ring round the blob (the field,
the wall, the hand) is in it: a ball is a round blob unlike its surroundings, with a shaded rim.
The blob's own pixels are not in the patch: on real images the sweep's blob of a ball is often
a fragment (the lit cap, a strip between two seams), and a network shown that mask learned to
trust its shape; without it one network ranked the ball first on 76 % of held-out days' RoboCup
images instead of 72 % (the same folds and seed; docs/RESULTS.md).
Colour is in the patch, but training rotates every patch's hue (`app.eval.ballness_train`), so
the scorer learns shape, shading and texture, not which colour the ball was on the training days.
The background channel gives back, colour-free, what the rotation hides of the surroundings: a
ball lies on the field or before a wall, a ceiling lamp (the RoboCup images' worst confuser)
does not. It is computed on the patch itself, so the sweep, the tracked blob and training see
the same thing; with it one network ranked the ball first on 81 % of held-out days' RoboCup
images instead of 74 % (two seeds; docs/RESULTS.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.result import Candidate
from tracklens.pipelines.ball.background import background_mask

PATCH_CHANNELS = 5  # B, G, R, relative size, background


def relative_size(radius: float, image_height: int) -> float:
    """The fourth channel: ln(r / image height), scaled to about -1..1 over the sizes a ball has
    (a RoboCup ball far off is 3 px of 800, a ball held before a camera a fifth of the height)."""
    return (math.log(max(radius, 0.5) / image_height) + 4.0) / 2.0


def candidate_patch(
    image_bgr: np.ndarray,
    centre: tuple[float, float],
    radius: float,
    size: int,
    context: float,
    background: Sequence[str],
) -> np.ndarray:
    """(5, size, size) float32: BGR in [-0.5, 0.5], `relative_size`, and 0.5 on the pixels of
    the named `background` colours (-0.5 elsewhere), of the circle at `centre` (full-resolution
    pixels). Outside the image the patch repeats the border pixels."""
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
    out = np.empty((PATCH_CHANNELS, size, size), np.float32)
    out[:3] = patch.transpose(2, 0, 1) / 255.0 - 0.5
    out[3] = relative_size(radius, image_bgr.shape[0])
    known = background_mask(cv2.cvtColor(patch, cv2.COLOR_BGR2HSV), background)
    out[4] = known / 255.0 - 0.5
    return out


def candidate_patches(
    image_bgr: np.ndarray,
    candidates: Sequence[Candidate],
    size: int,
    context: float,
    background: Sequence[str],
) -> np.ndarray:
    """(N, 5, size, size) float32: `candidate_patch` of each candidate."""
    out = np.empty((len(candidates), PATCH_CHANNELS, size, size), np.float32)
    for i, c in enumerate(candidates):
        out[i] = candidate_patch(image_bgr, c.centre, c.radius, size, context, background)
    return out
