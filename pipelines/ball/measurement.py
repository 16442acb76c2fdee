"""A detection as the tracker's measurement, and the track as the detector's expectation (beyond
paper 1, which takes the ground point of the blob's centroid at a fixed pixel noise).

- `measured_position`: the ball centre from the ground plane and the apparent radius
  (`pipelines.ball.ranging`), its pixel noise widened where the blob is not the whole ball: cut
  by the image border, or smaller than the ground plane expects there (partly hidden).
- `predicted_image`: where the track's predicted centre falls in the image, and how large the
  ball looks there, for ODM to weigh its blobs by (`pipelines.ball.odm`).
"""

from __future__ import annotations

import math

import numpy as np
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.odm import Detection
from tracklens.pipelines.ball.ranging import BallPosition, locate_ball
from tracklens.pipelines.ball.start_gate import cut_by_border
from tracklens.pipelines.ball.tracker import TrackerConfig


def hidden_part_px(camera: PinholeCamera, det: Detection, radius_m: float) -> float:
    """A blob smaller than the whole ball the ground plane expects there is partly hidden (a
    robot passing in front): its centroid moves towards the part seen, by about the hidden
    share of the radius (6.5 px with 16 % seen in exp1), so that is its uncertainty. A whole
    ball gives ~0."""
    expected = camera.expected_radius_px(det.u, det.v, radius_m)
    if expected is None:
        return 0.0
    seen = min(1.0, det.area_px / (math.pi * expected**2))
    return (1.0 - seen) * expected


def measured_position(
    camera: PinholeCamera,
    det: Detection,
    radius_m: float,
    tracker: TrackerConfig,
    radius_min_px: float,
    radius_max_rel_sigma: float,
) -> BallPosition | None:
    """The ball centre of `det`, with its covariance from pixel noise; None where neither range
    places it. The radius ranges only a whole ball (not cut by the border) of `radius_min_px`
    or more whose radius is sure to `radius_max_rel_sigma` of itself."""
    sigma_px = tracker.pixel_sigma
    clipped = cut_by_border(camera, det.u, det.v, det.radius_px)
    if clipped:
        # a ball cut by the image border has its centroid pulled inwards by up to its radius
        sigma_px = max(sigma_px, det.radius_px)
    else:
        sigma_px = max(sigma_px, hidden_part_px(camera, det, radius_m))
    usable = (
        not clipped
        and det.radius_px >= radius_min_px
        and det.radius_sigma_px <= radius_max_rel_sigma * det.radius_px
    )
    return locate_ball(
        camera,
        det.u,
        det.v,
        radius_m,
        sigma_px,
        tracker.measurement_floor_m,
        (det.radius_px, det.radius_sigma_px) if usable else None,
    )


def predicted_image(
    camera: PinholeCamera, xy: np.ndarray | None, height_m: float, radius_m: float
) -> tuple[tuple[float, float] | None, float | None]:
    """The pixel of the predicted ball centre (`xy` on the ground, `height_m` up) and its
    apparent radius f tan(asin(R / d)), d the camera's distance to it. (None, None) without a
    prediction or with the ball behind the camera."""
    if xy is None:
        return None, None
    centre = np.array([xy[0], xy[1], height_m])
    uv = camera.project(centre)
    if uv is None:
        return None, None
    d = float(np.linalg.norm(centre - camera.position))
    size = None if d <= radius_m else camera.focal_px * radius_m / math.sqrt(d * d - radius_m**2)
    return (float(uv[0]), float(uv[1])), size
