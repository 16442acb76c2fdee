"""An underexposed frame brought up to the brightness the colour search was made for.

Beyond the paper: its S and V bounds are constants, and so are the background colours'
(`background.py`: white is V 120 and more) and the learned scorer was trained on real images
whose brightest pixels are bright. In a dimmer room (a camera of fixed exposure, as robots'
often are) every pixel is darker by about one factor, and the ball's shaded half drops under
the V bound, the white wall out of "white", and the scorer's confidence under its threshold.

So a frame whose brightest pixels (the `quantile` of each pixel's largest channel) are under
`bright_level` is scaled by the gain that brings them to it, at most `max_gain`. A gain is the
same factor on B, G and R: hue and saturation are unchanged. The brightest 1 %, not 0.1 %: a
lamp in view of a dark room (0.3 % of ball2's frame drawn white, every pixel else at half its
brightness) would hold the 0.1 % level up, and the ball was then found on 172 of 841 frames
instead of 819. `bright_level` sits under the real training images' levels: ball2.mp4's frames
reach 169 and more, and of the 861 RoboCup images one (a dark hall, its ceiling lamps in
view, level 117) is brought up, its ball still chosen. A run starts brightening only at a gain
of `start_gain` or more, and then goes on until its frames reach `bright_level` by themselves: a
room near the level is not brightened one frame and left the next. The step is the camera's
side of the pipeline, not a detector's, so it runs before every ACD and ODM mode (the paper's
`literal` ones too); the eval's ACD section and `bench.dim_light` call the stages on the raw
frame and do not include it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from tracklens.pipelines.ranges import ranged


@dataclass(frozen=True)
class ExposureConfig:
    bright_level: int = ranged(160, ge=0, le=255)  # 0: never change a frame
    quantile: float = ranged(0.99, gt=0, le=1)
    max_gain: float = ranged(4.0, ge=1)
    start_gain: float = ranged(1.1, ge=1)  # the least gain that starts brightening (hysteresis)
    stride: int = ranged(4, gt=0)  # the level is read on every stride-th pixel and row


@dataclass(frozen=True)
class Exposure:
    """A frame's brightest pixels (`level`, 0-255) and the gain it is brought up by (1: none)."""

    level: int
    gain: float = 1.0


def exposure(image_bgr: np.ndarray, config: ExposureConfig, brightening: bool) -> Exposure:
    """How `image_bgr` is brought up; `brightening`: the frames before it were (hysteresis)."""
    if config.bright_level == 0:
        return Exposure(255)
    b, g, r = (image_bgr[:: config.stride, :: config.stride, k] for k in range(3))
    brightest = np.maximum(np.maximum(b, g), r)  # 10x faster than .max(axis=2) on this view
    cdf = np.cumsum(np.bincount(brightest.ravel(), minlength=256))
    level = int(np.searchsorted(cdf, config.quantile * cdf[-1]))
    gain = min(config.max_gain, config.bright_level / max(level, 1))
    if gain <= 1.0 or (gain < config.start_gain and not brightening):
        return Exposure(level)
    return Exposure(level, gain)


def exposed(image_bgr: np.ndarray, gain: float) -> np.ndarray:
    """`image_bgr` with every channel scaled by `gain` (clipped at 255); itself for gain 1."""
    if gain == 1.0:
        return image_bgr
    lut = np.clip(np.rint(np.arange(256) * gain), 0, 255).astype(np.uint8)
    return cv2.LUT(image_bgr, lut)
