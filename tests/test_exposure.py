"""An underexposed frame is brought up before the colour search (pipelines/ball/exposure.py)."""

from __future__ import annotations

import numpy as np
import pytest
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import BallSimulator, render_still
from tracklens.pipelines.ball.exposure import ExposureConfig, exposed, exposure_gain
from tracklens.pipelines.ball.pipeline import BallPipeline, BallPipelineConfig


def darkened(image: np.ndarray, gain: float) -> np.ndarray:
    return np.clip(np.rint(image * gain), 0, 255).astype(np.uint8)


def test_a_bright_frame_is_left_as_it_is() -> None:
    image = render_still(2.0, 0.0, ball_hue=110).image
    assert exposure_gain(image, ExposureConfig()) == 1.0
    assert exposed(image, 1.0) is image


@pytest.mark.parametrize("gain", [0.3, 0.45, 0.6])
def test_a_darkened_frame_is_brought_back_to_the_bright_level(gain: float) -> None:
    config = ExposureConfig()
    image = darkened(render_still(2.0, 0.0, ball_hue=110).image, gain)
    up = exposure_gain(image, config)
    assert up > 1.0
    brightest = np.quantile(exposed(image, up).max(axis=2), config.quantile)
    assert abs(brightest - config.bright_level) <= 3


def test_the_gain_is_bounded_and_can_be_switched_off() -> None:
    black = np.zeros((48, 64, 3), np.uint8)
    assert exposure_gain(black, ExposureConfig(max_gain=3.0)) == 3.0
    dim = darkened(render_still(2.0, 0.0, ball_hue=110).image, 0.4)
    assert exposure_gain(dim, ExposureConfig(bright_level=0)) == 1.0


def test_the_gain_keeps_hue_and_saturation() -> None:
    import cv2

    image = darkened(render_still(2.0, 0.0, ball_hue=110).image, 0.5)
    up = exposed(image, exposure_gain(image, ExposureConfig()))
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
