"""Frames of a camera mounted turned, turned back upright before the pipeline sees them.

The ball scorer learned the world upright: a ball is lit from above, and training mirrors its
patches left to right but never turns them (turning them cost the upright RoboCup days 48 of
their 635 first-ranked balls, docs/RESULTS.md). A camera mounted upside down or on its side
(`[camera] turn_deg`) sends its frames turned, and on them the search took the hand (ball2
turned 180 degrees: the ball within one radius on 506/841 frames; 90 degrees: 54/841). So the
ball run turns each frame back first, and the camera config describes the upright image.
"""

from __future__ import annotations

from collections.abc import AsyncIterable, AsyncIterator
from dataclasses import replace

import cv2
import numpy as np
from tracklens.drivers.messages import CameraFrame

# turn_deg (the frames turned clockwise from upright) -> the rotation that turns them back
_BACK = {90: cv2.ROTATE_90_COUNTERCLOCKWISE, 180: cv2.ROTATE_180, 270: cv2.ROTATE_90_CLOCKWISE}


def turned_size(width: int, height: int, turn_deg: int) -> tuple[int, int]:
    """A frame's (width, height) once turned by `turn_deg`, either way."""
    return (height, width) if turn_deg in (90, 270) else (width, height)


def upright_image(image: np.ndarray, turn_deg: int) -> np.ndarray:
    """A frame as the camera sent it, turned back upright."""
    return cv2.rotate(image, _BACK[turn_deg]) if turn_deg else image


def upright_point(
    u: float, v: float, width: int, height: int, turn_deg: int
) -> tuple[float, float]:
    """Pixel (u, v) of a sent frame `width` x `height`, in the frame turned back upright."""
    if turn_deg == 90:
        return v, width - 1 - u
    if turn_deg == 180:
        return width - 1 - u, height - 1 - v
    if turn_deg == 270:
        return height - 1 - v, u
    return u, v


async def upright_frames(messages: AsyncIterable[object], turn_deg: int) -> AsyncIterator[object]:
    """`messages` with each camera frame turned back upright; the rest as they come."""
    async for message in messages:
        if isinstance(message, CameraFrame):
            yield replace(message, image=upright_image(message.image, turn_deg))
        else:
            yield message
