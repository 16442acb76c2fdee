"""Copy-paste for the ball scorer's training: real balls pasted into other days' images.

Each RoboCup day shows its ball against one hall's floor, robots and light, and 37 days are few.
A pasted image takes a labelled ball from one day's image and lays it, as a feathered disc, on
an image of another day, at the same pixel and size: the cameras are one kind, mounted alike,
so a ball that was plausible there is plausible here (the same row, the same apparent size).
The sweep then runs on the pasted image as on any other, so the pasted ball's blobs are framed
as the sweep frames real ones, and the image's own blobs are its negatives. Only images of the
days a network trains on are pasted into each other: no held-out or calibration day is seen.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from tracklens.app.eval.ballness_data import Circle, ImageBlobs, LabelledFrame, image_blobs
from tracklens.app.eval.metrics import Box
from tracklens.pipelines.ball.acd import AcdConfig

MIN_DIAMETER = 6.0  # px: a smaller labelled ball is too few pixels to carry its look
MAX_ASPECT = 1.25  # a box further from square holds an occluded ball, or more than the ball
DISC = 0.94  # the pasted disc's radius against the box's mean half side (boxes are loose)
MARGIN = 4.0  # px kept between the pasted ball and a ball already in the image


def pasteable(box: Box, width: int, height: int) -> bool:
    """Whether a labelled ball is whole, round and large enough to paste."""
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    inside = x0 >= 1 and y0 >= 1 and x1 <= width - 2 and y1 <= height - 2
    return inside and max(w, h) >= MIN_DIAMETER and max(w, h) <= MAX_ASPECT * min(w, h)


def overlaps(box: Box, boxes: Sequence[Box]) -> bool:
    """Whether `box` comes within `MARGIN` of any of `boxes`."""
    x0, y0, x1, y1 = box
    return any(
        x0 - MARGIN < b1 and b0 - MARGIN < x1 and y0 - MARGIN < c1 and c0 - MARGIN < y1
        for b0, c0, b1, c1 in boxes
    )


def paste_ball(
    source: np.ndarray, box: Box, target: np.ndarray, target_frame: LabelledFrame
) -> tuple[np.ndarray, LabelledFrame]:
    """`target` with the ball in `source`'s `box` laid on it at the same pixel, and its frame
    with that ball added. The disc's edge is feathered over a tenth of its radius (at least a
    pixel), so that the paste leaves no hard rim for the network to learn."""
    x0, y0, x1, y1 = box
    u, v = (x0 + x1) / 2, (y0 + y1) / 2
    radius = DISC * ((x1 - x0) + (y1 - y0)) / 4
    height, width = target.shape[:2]
    reach = int(np.ceil(radius)) + 2
    c0, r0 = max(0, int(u) - reach), max(0, int(v) - reach)
    c1, r1 = min(width, int(u) + reach + 1), min(height, int(v) + reach + 1)
    rows, cols = np.mgrid[r0:r1, c0:c1]
    distance = np.hypot(cols + 0.5 - u, rows + 0.5 - v)
    feather = max(0.8, 0.08 * radius)
    alpha = np.clip((radius - distance) / feather + 0.5, 0.0, 1.0)[..., None]
    out = target.copy()
    blend = source[r0:r1, c0:c1] * alpha + target[r0:r1, c0:c1] * (1.0 - alpha)
    out[r0:r1, c0:c1] = np.rint(blend).astype(np.uint8)
    frame = LabelledFrame(
        f"{target_frame.name}+ball",
        target_frame.group,
        (*target_frame.balls, Circle.of_box(box)),
        (*target_frame.boxes, box),
    )
    return out, frame


def pasted_images(
    frames: Sequence[tuple[LabelledFrame, np.ndarray]],
    count: int,
    rng: np.random.Generator,
    config: AcdConfig,
    size: int,
    context: float,
) -> list[ImageBlobs]:
    """`count` pasted images of `frames` (RoboCup images: each pastes a ball of one day into an
    image of another), as the training sees them: their blobs, patches and labels."""
    sources = [
        (frame.group, image, box)
        for frame, image in frames
        for box in frame.boxes
        if pasteable(box, image.shape[1], image.shape[0])
    ]
    out: list[ImageBlobs] = []
    if not sources or len({frame.group for frame, _ in frames}) < 2:
        return out
    for _ in range(10 * count):
        if len(out) == count:
            break
        day, source, box = sources[int(rng.integers(len(sources)))]
        target_frame, target = frames[int(rng.integers(len(frames)))]
        if target_frame.group == day or overlaps(box, target_frame.boxes):
            continue
        image, frame = paste_ball(source, box, target, target_frame)
        out.append(image_blobs(image, frame, config, size, context))
    return out
