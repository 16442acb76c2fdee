"""Copy-paste for the scorer's training: a labelled ball laid on another day's image."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from tracklens.app.eval.ballness_data import Circle, LabelledFrame, image_blobs
from tracklens.app.eval.ballness_paste import paste_ball, pasteable, pasted_images
from tracklens.app.eval.ballness_train import TrainConfig, with_pasted
from tracklens.app.eval.metrics import Box
from tracklens.drivers.sim import render_still
from tracklens.pipelines.ball.acd import AcdConfig


def _ball_and_fields(days: tuple[str, ...]):
    """A rendered ball on the first day, and a bare field (BGR green) on each of the others."""
    still = render_still(3.0, 0.3, ball_hue=0, seed=1)
    t = still.truth
    box = (t.u - t.radius_px, t.v - t.radius_px, t.u + t.radius_px, t.v + t.radius_px)
    field = np.zeros_like(still.image)
    field[:] = (40, 140, 40)
    first, *others = days
    return [(_frame("ball.png", first, (box,)), still.image)] + [
        (_frame(f"field{n}.png", day, ()), field) for n, day in enumerate(others)
    ]


def _frame(name: str, day: str, boxes: tuple[Box, ...]) -> LabelledFrame:
    return LabelledFrame(name, day, tuple(Circle.of_box(b) for b in boxes), boxes)


def test_the_disc_is_the_source_s_pixels_and_the_rest_the_target_s() -> None:
    source = np.full((60, 80, 3), 200, np.uint8)
    target = np.full((60, 80, 3), 10, np.uint8)
    box = (30.0, 20.0, 50.0, 40.0)  # a ball of radius 10 at (40, 30)
    image, frame = paste_ball(source, box, target, _frame("t.jpg", "20240101", ()))
    assert image[30, 40].tolist() == [200, 200, 200]  # inside the disc
    assert image[30, 48].tolist() == [200, 200, 200]
    assert image[30, 52].tolist() == [10, 10, 10]  # beyond the box
    assert image[21, 31].tolist() == [10, 10, 10]  # the box's corner is not the ball's
    assert 10 < image[30, 49, 0] < 200  # the edge is feathered
    assert frame.group == "20240101" and frame.boxes == (box,)
    assert frame.balls == (Circle(40.0, 30.0, 10.0),)
    assert target.max() == 10  # the target image itself is left as it was


def test_only_whole_round_balls_of_some_size_are_pasted() -> None:
    assert pasteable((30, 20, 50, 40), 80, 60)
    assert not pasteable((0, 20, 20, 40), 80, 60)  # cut by the left border
    assert not pasteable((30, 20, 50, 50), 80, 60)  # 20x30: occluded, or more than a ball
    assert not pasteable((30, 20, 34, 24), 80, 60)  # 4 px across


def test_balls_are_pasted_across_days_only_and_labelled_as_balls() -> None:
    """A day with a rendered ball and a day of bare field: every pasted image is the field
    with the other day's ball on it, and the sweep finds that ball and labels it a ball."""
    frames = _ball_and_fields(("20240101", "20240202"))
    pasted = pasted_images(frames, 4, np.random.default_rng(0), AcdConfig(), 20, 1.6)
    assert len(pasted) == 4
    for blobs in pasted:
        assert (blobs.name, blobs.group, blobs.has_ball) == ("field0.png+ball", "20240202", True)
        assert (blobs.labels == 1).any()  # the field has no ball of its own


def test_no_ball_is_pasted_into_its_own_day() -> None:
    """A ball and a bare field of the same day: nothing to paste (what a paste adds is a scene
    round the ball that its day never showed)."""
    frames = _ball_and_fields(("20240101", "20240101"))
    assert pasted_images(frames, 3, np.random.default_rng(0), AcdConfig(), 20, 1.6) == []


def test_a_fold_pastes_only_within_its_own_training_days() -> None:
    """Trained on days a and b, a fold's pasted images are of a and b alone, though the frames
    it is handed hold day c too: a held-out day is neither a source nor a target."""
    frames = _ball_and_fields(("20240101", "20240202", "20240303"))
    config = replace(TrainConfig(data=Path(".")), pasted=6.0)
    images = [image_blobs(image, frame, AcdConfig(), 20, 1.6) for frame, image in frames[:2]]
    out = with_pasted(images, frames, config, seed=0)
    assert out[:2] == images and len(out) == 2 + 6
    assert {b.group for b in out[2:]} == {"20240202"}
