"""A coasting track whose window holds only a speck of the ball's hue looks over the whole frame,
and takes the most ball-like of its best blobs by shape (`BallPipeline._whole_frame`).

The ball is a real one: ball2.mp4's (MIT, Florian Trautweiler) frame 290, its labelled disc
pasted on a white wall, so that the shipped network scores it as it scores that video."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.app.config import load_pipeline_config, load_world
from tracklens.app.eval.ballness_data import read_video_labels
from tracklens.pipelines.ball.acd import HueInterval
from tracklens.pipelines.ball.odm import OdmConfig, ball_candidates, detect_ball
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.result import TrackState

ROOT = Path(__file__).resolve().parents[1]
WALL = 225  # grey level of the white wall
FIRST_SEEN, AWAY = (200, 240), (520, 240)  # where the ball is, then where it comes back


@pytest.fixture(scope="module")
def ball_disc(shared_data) -> tuple[np.ndarray, np.ndarray]:
    """ball2's frame 290 cut round its label: the square patch and the disc's pixels in it."""
    video = shared_data("ball_videos/ball2.mp4")
    ball = read_video_labels(shared_data("ball_videos/ball2.labels.csv"))[290]
    assert ball is not None
    cap = cv2.VideoCapture(str(video))
    try:
        cap.set(cv2.CAP_PROP_POS_FRAMES, 290)
        ok, frame = cap.read()
    finally:
        cap.release()
    assert ok
    r = math.ceil(ball.r * 1.3)
    u, v = round(ball.u), round(ball.v)
    patch = frame[v - r : v + r + 1, u - r : u + r + 1].copy()
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return patch, xx**2 + yy**2 <= (ball.r * 1.05) ** 2


def _wall(
    disc: tuple[np.ndarray, np.ndarray],
    ball_at: tuple[int, int] | None = None,
    speck_at: tuple[int, int] | None = None,
) -> np.ndarray:
    """A 640x480 white wall, the ball pasted at `ball_at`, a dot of its colour at `speck_at`."""
    patch, inside = disc
    image = np.full((480, 640, 3), WALL, np.uint8)
    if ball_at is not None:
        r = patch.shape[0] // 2
        u, v = ball_at
        image[v - r : v + r + 1, u - r : u + r + 1][inside] = patch[inside]
    if speck_at is not None:
        colour = tuple(int(c) for c in np.median(patch[inside], axis=0))
        cv2.circle(image, speck_at, 4, colour, -1)
    return image


def _last_detection(ball_disc, coast_whole_frame: bool):
    """Ten frames of the ball, three of none (the track coasts), then a speck where the track
    expects the ball and the ball far from it: the last frame's state and detection."""
    world = load_world(ROOT / "configs" / "ball2.toml")
    config = replace(load_pipeline_config(None, world), coast_whole_frame=coast_whole_frame)
    pipeline = BallPipeline(config, world.camera)
    frames = (
        [_wall(ball_disc, FIRST_SEEN)] * 10
        + [_wall(ball_disc)] * 3
        + [_wall(ball_disc, AWAY, speck_at=FIRST_SEEN)]
    )
    result = None
    for k, frame in enumerate(frames):
        result = pipeline.on_frame(k * 33_333_333, frame)
        if k == 9:
            assert result.state is TrackState.TRACKING
    assert result is not None and result.odm is not None
    return result.state, result.odm.detection


def test_a_coasting_track_finds_the_ball_away_from_its_window(ball_disc) -> None:
    state, det = _last_detection(ball_disc, coast_whole_frame=True)
    assert state is TrackState.COASTING  # three frames of nothing, and a far jump
    assert det is not None and det.confidence is not None and det.confidence >= 0.5
    assert math.hypot(det.u - AWAY[0], det.v - AWAY[1]) < 20.0  # the ball's radius: 33 px
    assert det.radius_px > 20.0


def test_without_the_rescue_the_window_keeps_its_speck(ball_disc) -> None:
    _, det = _last_detection(ball_disc, coast_whole_frame=False)
    assert det is not None and math.hypot(det.u - FIRST_SEEN[0], det.v - FIRST_SEEN[1]) < 2.0
    assert det.confidence is not None and det.confidence < 0.5


def test_candidates_come_best_fit_first() -> None:
    """`ball_candidates` ranks as ODM's own choice does: its first is `detect_ball`'s blob."""
    image = np.full((240, 320, 3), WALL, np.uint8)
    green = (40, 180, 40)  # BGR: hue 60, saturated
    cv2.circle(image, (80, 120), 25, green, -1)  # a disc: the best fit
    cv2.rectangle(image, (180, 60), (300, 90), green, -1)  # a bar: round it is not
    cv2.circle(image, (250, 180), 6, green, -1)  # a small dot: little evidence
    config = OdmConfig()
    hue = HueInterval(50, 70)
    mask, found = ball_candidates(image, hue, config, background=(), count=2)
    assert len(found) == 2
    assert math.hypot(found[0].u - 80, found[0].v - 120) < 1.0
    only = detect_ball(image, hue, config, background=()).detection
    assert only is not None and (only.u, only.v) == (found[0].u, found[0].v)
    assert mask.shape == (240, 320) and mask.max() == 1
    assert len(ball_candidates(image, hue, config, background=(), count=5)[1]) == 3
