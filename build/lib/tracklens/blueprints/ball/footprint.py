"""The camera's ground footprint: what it sees of the ground, in the robot frame."""

from __future__ import annotations

import numpy as np
from tracklens.blueprints.ball.style import TOPDOWN_RANGE_M
from tracklens.blueprints.common import closed
from tracklens.pipelines.ball.ground_plane import PinholeCamera


def camera_footprint(camera: PinholeCamera, max_range_m: float = TOPDOWN_RANGE_M) -> np.ndarray:
    """The image border projected on the ground (robot frame, m), closed; clipped at max_range_m.

    Border pixels above the horizon, or seen farther than max_range_m, are put at max_range_m
    along their ray's horizontal direction.
    """
    w, h = camera.width - 1, camera.height - 1
    n = 16
    s = np.linspace(0.0, 1.0, n, endpoint=False)
    border = np.concatenate(
        [
            np.column_stack([s * w, np.full(n, h)]),  # bottom, left to right
            np.column_stack([np.full(n, w), h - s * h]),  # right, bottom to top
            np.column_stack([w - s * w, np.zeros(n)]),  # top, right to left
            np.column_stack([np.zeros(n), s * h]),  # left, top to bottom
        ]
    )
    pts = []
    for u, v in border:
        g = camera.pixel_to_ground(float(u), float(v))
        if g is None or float(np.hypot(*g)) > max_range_m:
            d = camera.ray(float(u), float(v))[:2]
            norm = float(np.hypot(*d))
            if norm < 1e-12:
                continue
            g = d / norm * max_range_m
        pts.append(g)
    return closed(np.asarray(pts))
