"""An underexposed frame is brought up before the colour search (pipelines/ball/exposure.py)."""

from __future__ import annotations

import numpy as np
import pytest
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import BallSimulator, render_still
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.exposure import ExposureConfig, exposed, exposure
from tracklens.pipelines.ball.pipeline import BallPipeline


def darkened(image: np.ndarray, gain: float) -> np.ndarray:
    return np.clip(np.rint(image * gain), 0, 255).astype(np.uint8)


def test_a_bright_frame_is_left_as_it_is() -> None:
    image = render_still(2.0, 0.0, ball_hue=110).image
    assert exposure(image, ExposureConfig(), brightening=False).gain == 1.0
    assert exposed(image, 1.0) is image


@pytest.mark.parametrize("gain", [0.3, 0.45, 0.6])
def test_a_darkened_frame_is_brought_back_to_the_bright_level(gain: float) -> None:
    config = ExposureConfig()
    image = darkened(render_still(2.0, 0.0, ball_hue=110).image, gain)
    up = exposure(image, config, brightening=False).gain
    assert up > 1.0
    # read as the step reads it (every `stride`-th pixel): brought up, the frame is at the level
    again = exposure(exposed(image, up), config, brightening=True)
    assert abs(again.level - config.bright_level) <= 2 and again.gain < 1.02


def test_the_gain_is_bounded_and_can_be_switched_off() -> None:
    black = np.zeros((48, 64, 3), np.uint8)
    assert exposure(black, ExposureConfig(max_gain=3.0), brightening=False).gain == 3.0
    dim = darkened(render_still(2.0, 0.0, ball_hue=110).image, 0.4)
    assert exposure(dim, ExposureConfig(bright_level=0), brightening=False).gain == 1.0


def test_a_frame_just_under_the_level_starts_no_brightening_but_one_in_a_streak_goes_on() -> None:
    """Hysteresis: a gain under `start_gain` does not start brightening (a room near the level
    would flicker between brightened and not); once brightening, it goes on to the level."""
    config = ExposureConfig()
    image = render_still(2.0, 0.0, ball_hue=110).image
    level = exposure(image, config, brightening=False).level
    near = darkened(image, 0.97 * config.bright_level / level)  # needs a gain of about 1.03
    assert exposure(near, config, brightening=False).gain == 1.0
    assert 1.0 < exposure(near, config, brightening=True).gain < config.start_gain


def test_the_pipeline_tells_each_streak_once() -> None:
    """Dark, dark, near the level, bright, bright: one event as the streak starts, one as it
    ends."""
    sim = BallSimulator()
    image = render_still(2.0, 0.0, ball_hue=110).image
    config = ExposureConfig()
    level = exposure(image, config, brightening=False).level
    frames = [
        darkened(image, 0.4),
        darkened(image, 0.4),
        darkened(image, 0.97 * config.bright_level / level),
        image,
        image,
    ]
    pipeline = BallPipeline(
        BallPipelineConfig(ball_radius_m=sim.ball_radius_m), pinhole_from_sim(sim.camera)
    )
    events = [
        [e for e in pipeline.on_frame(i, f).events if "xposure" in e or "underexposed" in e]
        for i, f in enumerate(frames)
    ]
    assert [len(e) for e in events] == [1, 0, 0, 1, 0]
    assert events[0][0].startswith("frame underexposed") and events[0][0].endswith(", to 160")
    assert events[3][0].startswith("exposure normal again")


def test_the_gain_keeps_hue_and_saturation() -> None:
    import cv2

    image = darkened(render_still(2.0, 0.0, ball_hue=110).image, 0.5)
    up = exposed(image, exposure(image, ExposureConfig(), brightening=False).gain)
    before = cv2.cvtColor(image, cv2.COLOR_BGR2HSV).astype(int)
    after = cv2.cvtColor(up, cv2.COLOR_BGR2HSV).astype(int)
    lit = (before[..., 2] > 40) & (after[..., 2] < 250)
    assert np.median(np.abs(after[..., 0] - before[..., 0])[lit]) <= 1
    assert np.median(np.abs(after[..., 1] - before[..., 1])[lit]) <= 3


def test_the_pipeline_finds_the_ball_in_a_dark_frame_and_says_it_brought_it_up() -> None:
    """A frame at a third of its brightness: the ball's shading is under the sweep's V bound,
    and the scorer has never seen so dark a ball. Brought up, it is found; left, it is not."""
    still = render_still(2.0, 0.0, ball_hue=110)
    sim = BallSimulator()
    camera = pinhole_from_sim(sim.camera)
    dark = darkened(still.image, 0.3)
    found = {}
    for level in (ExposureConfig().bright_level, 0):
        config = BallPipelineConfig(
            ball_radius_m=sim.ball_radius_m, exposure=ExposureConfig(bright_level=level)
        )
        pipeline = BallPipeline(config, camera)
        result = pipeline.on_frame(0, dark)
        found[level] = result.acd is not None and result.acd.chosen is not None
        told = [e for e in result.events if e.startswith("frame underexposed")]
        assert bool(told) == (level > 0)
        if found[level]:
            chosen = result.acd.chosen
            rows, cols = np.nonzero(still.ball_mask)
            off = np.hypot(chosen.centre[0] - cols.mean(), chosen.centre[1] - rows.mean())
            assert off < chosen.radius
    assert found == {ExposureConfig().bright_level: True, 0: False}


def test_the_search_made_off_the_loop_brings_the_frame_up_too() -> None:
    """A live run's search (`colour_search`, on another thread) is handed the raw frame."""
    still = render_still(2.0, 0.0, ball_hue=110)
    sim = BallSimulator()
    dark = darkened(still.image, 0.3)
    chosen = {}
    for level in (ExposureConfig().bright_level, 0):
        config = BallPipelineConfig(
            ball_radius_m=sim.ball_radius_m, exposure=ExposureConfig(bright_level=level)
        )
        pipeline = BallPipeline(config, pinhole_from_sim(sim.camera), search_elsewhere=True)
        chosen[level] = pipeline.colour_search(dark).chosen is not None
    assert chosen == {ExposureConfig().bright_level: True, 0: False}
