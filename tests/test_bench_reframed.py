"""`bench.reframed_video`: the video at a lower frame rate, or the ball farther off. The labels
must follow the frames: a mapped label sits on the mapped ball."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import Circle, read_video_labels

from bench.reframed_video import (
    TURNS,
    reframed,
    rolled,
    rolled_ball,
    shrunk,
    shrunk_ball,
    turned_ball,
)


def _frame(ball: Circle, size: tuple[int, int] = (640, 480)) -> np.ndarray:
    """A grey wall, a red disc at `ball`."""
    image = np.full((size[1], size[0], 3), 200, np.uint8)
    cv2.circle(image, (round(ball.u), round(ball.v)), round(ball.r), (0, 0, 255), -1)
    return image


def _red_centre(image: np.ndarray) -> tuple[float, float, float]:
    red = ((image[..., 2] > 150) & (image[..., 1] < 100)).astype(np.uint8)
    m = cv2.moments(red, binaryImage=True)
    return m["m10"] / m["m00"], m["m01"] / m["m00"], float(np.sqrt(m["m00"] / np.pi))


def test_a_shrunk_label_sits_on_the_shrunk_ball() -> None:
    ball = Circle(500.0, 100.0, 40.0)
    out = shrunk(_frame(ball), 0.5)
    u, v, r = _red_centre(out)
    mapped = shrunk_ball(ball, 640, 480, 0.5)
    assert out.shape == (480, 640, 3)
    assert abs(u - mapped.u) < 1.0 and abs(v - mapped.v) < 1.0
    assert abs(r - mapped.r) < 1.0
    assert abs(mapped.r - 20.0) < 1e-9
    assert np.all(out[0, 0] == 200)  # the border is the wall's colour


def test_every_other_frame_with_its_label(tmp_path: Path) -> None:
    video = tmp_path / "in.mp4"
    balls = {n: Circle(100.0 + 20 * n, 200.0, 30.0) for n in range(6)}
    balls[4] = None  # hidden: stays hidden, as frame 2 of the copy
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (640, 480))
    for n in range(6):
        writer.write(_frame(balls[n] or Circle(0.0, 0.0, 0.0)))
    writer.release()
    out, labels = tmp_path / "out.mp4", tmp_path / "out.labels.csv"
    reframed(video, balls, 2, 1.0, out, labels)
    kept = read_video_labels(labels)
    assert sorted(kept) == [0, 1, 2]
    cap = cv2.VideoCapture(str(out))
    assert abs(cap.get(cv2.CAP_PROP_FPS) - 15.0) < 0.01
    frames = []
    while (got := cap.read())[0]:
        frames.append(got[1])
    assert len(frames) == 3
    assert kept[2] is None
    for n, image in enumerate(frames[:2]):
        label = kept[n]
        assert label is not None and label == balls[2 * n]
        u, _, _ = _red_centre(image)
        assert abs(u - label.u) < 2.0


def test_a_turned_label_sits_on_the_turned_ball() -> None:
    ball = Circle(500.0, 100.0, 30.0)
    image = _frame(ball)
    for degrees, code in TURNS.items():
        u, v, _ = _red_centre(cv2.rotate(image, code))
        mapped = turned_ball(ball, 640, 480, degrees)
        assert abs(u - mapped.u) < 1.0 and abs(v - mapped.v) < 1.0, degrees


def test_a_rolled_label_sits_on_the_rolled_ball() -> None:
    ball = Circle(500.0, 100.0, 30.0)
    out = rolled(_frame(ball), 30.0)
    u, v, r = _red_centre(out)
    mapped = rolled_ball(ball, 640, 480, 30.0)
    assert abs(u - mapped.u) < 1.0 and abs(v - mapped.v) < 1.0
    assert abs(r - 30.0) < 1.0
    # anticlockwise as seen: about the centre (319.5, 239.5), v pointing down
    dx, dy, a = ball.u - 319.5, ball.v - 239.5, np.radians(30.0)
    assert abs(mapped.u - (319.5 + dx * np.cos(a) + dy * np.sin(a))) < 1e-6
    assert abs(mapped.v - (239.5 - dx * np.sin(a) + dy * np.cos(a))) < 1e-6
