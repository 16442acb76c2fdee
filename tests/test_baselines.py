"""The benchmark's baseline detectors on hand-drawn frames."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from tracklens.pipelines.baselines.camshift import CamShiftConfig, CamShiftTracker
from tracklens.pipelines.baselines.hough import HoughConfig, detect_circle

GREEN = (40, 140, 40)
ORANGE = (0, 120, 255)


def frame(centre: tuple[int, int] | None, radius: int = 15) -> np.ndarray:
    rng = np.random.default_rng(0)
    img = np.full((240, 320, 3), GREEN, np.uint8)
    img = np.clip(img + rng.normal(0, 3, img.shape), 0, 255).astype(np.uint8)
    if centre is not None:
        cv2.circle(img, centre, radius, ORANGE, -1, lineType=cv2.LINE_AA)
    return img


def test_hough_finds_the_disk_and_nothing_on_a_plain_field():
    c = detect_circle(frame((200, 90)), HoughConfig())
    assert c is not None
    assert np.hypot(c.u - 200, c.v - 90) < 2.0 and abs(c.radius_px - 15) < 3
    assert detect_circle(frame(None), HoughConfig()) is None


def test_camshift_follows_the_moving_disk_and_loses_it_when_it_is_gone():
    tracker = CamShiftTracker(frame((60, 120)), (50, 110, 20, 20), CamShiftConfig())
    for x in range(64, 160, 4):  # 4 px a frame: within the window's reach
        got = tracker.step(frame((x, 120)))
        assert got is not None and np.hypot(got.u - x, got.v - 120) < 2.0
    assert tracker.step(frame(None)) is None


def test_camshift_needs_a_window():
    with pytest.raises(ValueError, match="positive size"):
        CamShiftTracker(frame((60, 120)), (50, 110, 0, 20), CamShiftConfig())
