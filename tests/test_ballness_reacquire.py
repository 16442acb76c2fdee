"""The reacquire threshold: calibrated on the blobs of each day's ball colour only."""

from __future__ import annotations

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import ImageBlobs
from tracklens.app.eval.ballness_reacquire import ball_interval, blob_hues, of_ball_colour
from tracklens.app.eval.ballness_train import calibrate
from tracklens.pipelines.ball.acd import AcdConfig

CONFIG = AcdConfig()


def _patch(hue: int | None, background: bool = False) -> np.ndarray:
    """A (4, 20, 20) uint8 patch of one colour (None: grey), flagged background or not."""
    hsv = np.full((20, 20, 3), (hue or 0, 0 if hue is None else 220, 200), np.uint8)
    bgr = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)
    flag = np.full((20, 20, 1), 255 if background else 0, np.uint8)
    return np.concatenate([bgr, flag], axis=2).transpose(2, 0, 1)


def _image(group: str, has_ball: bool, blobs: list[tuple[int, bool]]) -> ImageBlobs:
    """An image whose blobs are (hue, is the ball)."""
    n = len(blobs)
    return ImageBlobs(
        f"{group}-{has_ball}",
        group,
        has_ball,
        np.stack([_patch(h) for h, _ in blobs]),
        np.zeros(n, np.float32),
        np.array([int(ball) for _, ball in blobs], np.uint8),
        np.array([ball for _, ball in blobs]),
    )


def test_a_blob_s_hue_is_that_of_its_coloured_centre() -> None:
    hues = blob_hues(np.stack([_patch(30), _patch(175), _patch(None), _patch(30, True)]), CONFIG)
    assert abs(hues[0] - 30) <= 1 and abs((hues[1] - 175 + 90) % 180 - 90) <= 1
    assert np.isnan(hues[2]) and np.isnan(hues[3])  # grey; a background colour


def test_a_day_s_ball_interval_is_refined_like_acd_s() -> None:
    iv = ball_interval(np.array([28.0, 30.0, 32.0]), CONFIG)
    assert iv is not None and iv.contains(30) and not iv.contains(45)
    assert (iv.hi - iv.lo) + 1 >= CONFIG.refine_min_width
    wraps = ball_interval(np.array([178.0, 2.0]), CONFIG)
    assert wraps is not None and wraps.lo > wraps.hi and wraps.contains(0) and wraps.contains(179)
    assert ball_interval(np.array([np.nan]), CONFIG) is None


def test_narrowed_to_the_ball_s_colour_a_lower_threshold_calibrates() -> None:
    """A confuser of another colour outscores the ball: at a first start no threshold takes the
    ball; of the ball's colour, the ball wins and the ball-less image's yellow blob is lower."""
    images = [
        _image("d", True, [(30, True), (100, False)]),
        _image("d", False, [(100, False), (31, False)]),
        _image("e", False, [(60, False)]),  # a day without a ball: no colour, left out
    ]
    confidences = [np.array([0.7, 0.95]), np.array([0.9, 0.5]), np.array([0.8])]
    assert calibrate(images, confidences) > 0.9
    narrowed, kept = of_ball_colour(images, confidences, CONFIG)
    assert [i.name for i in narrowed] == ["d-True", "d-False"]
    assert [k.tolist() for k in kept] == [[0.7], [0.5]]
    assert 0.5 < calibrate(narrowed, kept) <= 0.7
