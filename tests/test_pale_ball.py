"""A pale ball in a grey scene: the search's second sweep under the paper's S floor, and the
track's colour thresholded at the ball's own S (`masks.saturation_floor`, `refine.ball_s_floor`).

The real case is ball2.mp4 (MIT, Florian Trautweiler) with every pixel's S scaled by 0.45, as
`bench.darkened_video --saturation 0.45` makes it: the ball at a median S of 50, under 60."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.app.config import load_pipeline_config, load_world
from tracklens.app.eval.ballness_data import Circle, read_video_labels
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour
from tracklens.pipelines.ball.acd.masks import saturation_floor
from tracklens.pipelines.ball.pipeline import BallPipeline

from bench.darkened_video import paler

ROOT = Path(__file__).resolve().parents[1]
PALE = 0.45  # the S scale of the washed-out copy


def _frames(video: Path, first: int, last: int) -> list[np.ndarray]:
    cap = cv2.VideoCapture(str(video))
    frames = []
    try:
        for index in range(last + 1):
            ok, frame = cap.read()
            assert ok, f"{video}: ended before frame {index}"
            if index >= first:
                frames.append(paler(frame, PALE))
    finally:
        cap.release()
    return frames


def _near(centre: tuple[float, float], ball: Circle | None) -> bool:
    return ball is not None and math.hypot(centre[0] - ball.u, centre[1] - ball.v) <= ball.r


def test_the_floor_comes_down_only_in_a_grey_scene() -> None:
    rng = np.random.default_rng(0)
    grey = rng.integers(5, 16, (240, 320), dtype=np.uint8)  # median S 10
    colourful = rng.integers(80, 160, (240, 320), dtype=np.uint8)
    config = AcdConfig()
    assert saturation_floor(grey, config) == 30  # 3 x 10, at s_min_grey
    assert saturation_floor(grey + 5, config) == 45  # 3 x 15
    assert saturation_floor(colourful, config) == config.s_min
    assert saturation_floor(grey, replace(config, s_min_grey=60)) == config.s_min


@pytest.fixture(scope="module")
def pale_ball2(shared_data):
    """Frames 40-139 of ball2 washed out, and their labels."""
    video = shared_data("ball_videos/ball2.mp4")
    labels = read_video_labels(shared_data("ball_videos/ball2.labels.csv"))
    return _frames(video, 40, 139), [labels.get(i) for i in range(40, 140)]


def test_a_pale_ball_is_found_under_the_papers_floor(pale_ball2) -> None:
    frames, balls = pale_ball2
    picked = [(f, b) for f, b in zip(frames, balls, strict=True) if b is not None][::10]
    assert len(picked) >= 8

    def hits(config: AcdConfig) -> tuple[int, list[int | None]]:
        results = [detect_colour(f, config) for f, _ in picked]
        found = sum(
            r.chosen is not None and _near(r.chosen.centre, b)
            for r, (_, b) in zip(results, picked, strict=True)
        )
        return found, [r.s_floor for r in results if r.chosen is not None]

    found, floors = hits(AcdConfig())
    only_at_60, _ = hits(AcdConfig(s_min_grey=60))
    print(f"\npale ball2: found on {found}/{len(picked)}, floors {floors}; at S 60 {only_at_60}")
    assert found >= 0.8 * len(picked)
    assert only_at_60 <= 0.3 * len(picked)
    # found under 60 on most frames, at the ball's own S, which lies above the grey scene's 30
    pale = [f for f in floors if f is not None]
    assert len(pale) >= 0.5 * len(picked) and all(30 <= f < 60 for f in pale)


def test_a_pale_ball_is_tracked_whole(pale_ball2) -> None:
    """ODM thresholds a pale ball's colour at its own S, not the paper's 60, where it sees the
    ball's lit fragments only."""
    frames, balls = pale_ball2
    world = load_world(ROOT / "configs" / "ball2.toml")

    def whole(s_min_grey: int) -> int:
        config = load_pipeline_config(None, world)
        config = replace(config, acd=replace(config.acd, s_min_grey=s_min_grey))
        pipeline = BallPipeline(config, world.camera)
        count = 0
        for k, (frame, ball) in enumerate(zip(frames, balls, strict=True)):
            odm = pipeline.on_frame(k * 33_333_333, frame).odm
            det = None if odm is None else odm.detection
            if det is not None and ball is not None and _near((det.u, det.v), ball):
                count += 0.67 <= det.radius_px / ball.r <= 1.5
        return count

    at_its_own, at_60 = whole(AcdConfig().s_min_grey), whole(AcdConfig().s_min)
    print(f"\npale ball2, frames with the whole ball: {at_its_own} (at S 60: {at_60})")
    assert at_its_own >= at_60 + 15


@pytest.mark.parametrize("mode", ["literal", "rules"])
def test_the_papers_floor_stays_outside_the_default_mode(pale_ball2, mode: str) -> None:
    """Literal mode is the paper's constant floor; rules mode always chooses, so no frame of it
    says "no ball" and asks for a paler one."""
    frame = pale_ball2[0][20]
    hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
    assert saturation_floor(hsv[..., 1], AcdConfig()) < AcdConfig().s_min  # a grey scene
    result = detect_colour(frame, AcdConfig(mode=mode))
    at_60 = detect_colour(frame, AcdConfig(mode=mode, s_min_grey=60))
    assert result.s_floor is None and result.interval == at_60.interval
    assert len(result.candidates) == len(at_60.candidates)
