"""`bench.darkened_video.recoloured`: another colour of ball in the same hand. Only the ball's
own hue turns; the fingers round it keep theirs, as round a real ball of another colour."""

from __future__ import annotations

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import Circle

from bench.darkened_video import BRIDGED_REACH, bridged, main, recoloured


def _hsv_image(size: int = 120) -> np.ndarray:
    """A white wall, a green ball (hue 45) at the centre, a finger of skin (hue 10) touching it
    inside the recoloured disc's margin."""
    hsv = np.zeros((size, size, 3), np.uint8)
    hsv[...] = (0, 10, 230)
    ball = np.zeros((size, size), np.uint8)
    cv2.circle(ball, (60, 60), 30, 255, -1)
    hsv[ball > 0] = (45, 150, 180)
    hsv[25:95, 91:96] = (10, 120, 170)  # within 1.2 radii of the centre, outside the ball
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


def test_only_the_balls_own_hue_turns() -> None:
    image = _hsv_image()
    out = cv2.cvtColor(recoloured(image, Circle(60.0, 60.0, 30.0), -35, 1.0), cv2.COLOR_BGR2HSV)
    ball_hue = int(np.median(out[50:70, 50:70, 0]))
    finger_hue = int(np.median(out[40:80, 92:95, 0]))
    assert abs(ball_hue - 10) <= 1  # 45 - 35
    assert abs(finger_hue - 10) <= 1  # untouched
    before = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)  # (HSV and back: within 2 levels)
    assert np.abs(out[40:80, 92:95].astype(int) - before[40:80, 92:95]).max() <= 2


def test_saturation_scales_the_ball_only() -> None:
    image = _hsv_image()
    out = cv2.cvtColor(recoloured(image, Circle(60.0, 60.0, 30.0), 0, 0.5), cv2.COLOR_BGR2HSV)
    assert abs(int(np.median(out[50:70, 50:70, 1])) - 75) <= 3  # 150 x 0.5
    assert abs(int(np.median(out[40:80, 92:95, 1])) - 120) <= 3  # the finger's own


def test_a_finger_across_the_disc_keeps_its_hue() -> None:
    """A finger over about 40 % of the labelled disc: the ball's own hue is its pixels' circular
    median, which the finger does not move (their mean it would, to 31), so it is not turned."""
    hsv = np.zeros((120, 120, 3), np.uint8)
    hsv[...] = (0, 10, 230)
    cv2.circle(hsv, (60, 60), 30, (45, 150, 180), -1)
    hsv[30:90, 60:80] = (10, 120, 170)  # over the disc's middle: about 40 % of it
    image = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)
    out = cv2.cvtColor(recoloured(image, Circle(60.0, 60.0, 30.0), -35, 1.0), cv2.COLOR_BGR2HSV)
    assert abs(int(np.median(out[50:70, 40:55, 0])) - 10) <= 1  # the ball: 45 - 35
    assert abs(int(np.median(out[40:80, 65:75, 0])) - 10) <= 1  # the finger: its own 10


def test_a_red_ball_across_hue_zero_turns_whole() -> None:
    """Hues on both sides of 0/180 are one colour: all of the ball turns."""
    hsv = np.zeros((120, 120, 3), np.uint8)
    hsv[...] = (0, 10, 230)
    cv2.circle(hsv, (60, 60), 30, (176, 180, 180), -1)
    right = np.zeros((120, 120), bool)
    right[:, 60:] = True
    hsv[right & (hsv[..., 0] == 176)] = (3, 180, 180)  # its right half just past 0
    image = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)
    out = cv2.cvtColor(recoloured(image, Circle(60.0, 60.0, 30.0), 60, 1.0), cv2.COLOR_BGR2HSV)
    assert abs(int(np.median(out[50:70, 35:50, 0])) - 56) <= 1  # 176 + 60 - 180
    assert abs(int(np.median(out[50:70, 65:80, 0])) - 63) <= 1  # 3 + 60


def test_a_grey_ball_is_turned_whole() -> None:
    """No pixel of the disc has S for a hue of its own: the whole grown disc turns, as a ball
    made of another colour would."""
    hsv = np.zeros((120, 120, 3), np.uint8)
    hsv[...] = (0, 10, 230)
    cv2.circle(hsv, (60, 60), 30, (45, 20, 180), -1)
    image = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)
    out = cv2.cvtColor(recoloured(image, Circle(60.0, 60.0, 30.0), 0, 4.0), cv2.COLOR_BGR2HSV)
    assert int(np.median(out[50:70, 50:70, 1])) >= 70  # 20 x 4
    assert out is not image


def test_the_ball_is_bridged_over_short_hidden_gaps_and_past_a_runs_ends() -> None:
    """Frames labelled hidden that still show the ball (cut by the border, blurred) are
    recoloured too: across a gap of 3 frames the circle is interpolated, beyond a run's last
    frame it moves on at the run's velocity, and a long gap's middle stays untouched."""
    labels: dict[int, Circle | None] = {f: None for f in range(40)}
    for f in (0, 1, 2, 6, 7, 8):
        labels[f] = Circle(10.0 * f, 100.0, 20.0)
    balls = bridged(labels)
    assert balls[4].circle == Circle(40.0, 100.0, 20.0)  # halfway from frame 2 to frame 6
    assert (balls[3].hue_frame, balls[5].hue_frame) == (2, 6)  # the nearest labelled frame's hue
    assert balls[7].circle == labels[7] and balls[7].hue_frame == 7
    assert balls[8 + BRIDGED_REACH].circle == Circle(80.0 + 10.0 * BRIDGED_REACH, 100.0, 20.0)
    assert balls[8 + BRIDGED_REACH].hue_frame == 8
    assert 8 + BRIDGED_REACH + 1 not in balls and 30 not in balls
    assert balls[4].disc > balls[7].disc  # a guessed circle's disc is grown more


def test_a_bridged_frame_turns_the_hue_it_is_given() -> None:
    """A disc bridged onto the hand, the ball at its edge: the hand's pixels are its median, so
    the neighbouring frame's ball hue is what picks the pixels that turn."""
    hsv = np.zeros((120, 120, 3), np.uint8)
    hsv[...] = (10, 120, 170)  # the hand fills the frame
    cv2.circle(hsv, (100, 60), 15, (45, 150, 180), -1)  # the ball at the disc's edge
    image = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)
    guessed = Circle(60.0, 60.0, 30.0)
    own = cv2.cvtColor(recoloured(image, guessed, -35, 1.0, None, 1.6), cv2.COLOR_BGR2HSV)
    given = cv2.cvtColor(recoloured(image, guessed, -35, 1.0, 45, 1.6), cv2.COLOR_BGR2HSV)
    assert abs(int(np.median(own[40:80, 40:80, 0])) - 155) <= 1  # the hand turned: 10 - 35
    assert abs(int(np.median(given[40:80, 40:80, 0])) - 10) <= 1  # the hand kept
    assert abs(int(np.median(given[55:65, 95:105, 0])) - 10) <= 1  # the ball turned: 45 - 35


def test_the_bench_keeps_its_copies_where_asked(tmp_path, capsys) -> None:
    """`--keep DIR`: the recoloured, darkened copy is written there and kept (every frame of
    the video, at its size, the ball's hue turned), so that `eval-video --out` can draw its
    misses, with the run's rows beside it."""
    video = tmp_path / "v.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    for i in range(8):
        image = np.full((480, 640, 3), 170, np.uint8)
        cv2.circle(image, (200 + 10 * i, 240), 30, (40, 180, 120), -1)
        writer.write(image)
    writer.release()
    labels = tmp_path / "v.labels.csv"
    rows = "".join(f"{i},{200 + 10 * i},240,30,1\n" for i in range(8))
    labels.write_text("frame,u,v,radius_px,visible\n" + rows)
    kept = tmp_path / "kept"
    argv = ["--video", str(video), "--labels", str(labels), "--gains", "0.8"]
    main([*argv, "--ball-hue", "-20", "--keep", str(kept)])
    copy = kept / "v-x0.8.mp4"
    cap = cv2.VideoCapture(str(copy))
    frames = []
    while (frame := cap.read())[0]:
        frames.append(frame[1])
    assert len(frames) == 8 and frames[0].shape == (480, 640, 3)
    ball = np.full((1, 1, 3), (40, 180, 120), np.uint8)
    ball_hue = int(cv2.cvtColor(ball, cv2.COLOR_BGR2HSV)[0, 0, 0])
    copy_hue = int(cv2.cvtColor(frames[3], cv2.COLOR_BGR2HSV)[240, 230, 0])  # its centre
    assert abs(copy_hue - (ball_hue - 20)) <= 2
    out = capsys.readouterr().out
    assert f"kept {copy}" in out and "| 0.8 |" in out
    rows = (kept / "v-x0.8.tracks.csv").read_text().splitlines()
    assert len(rows) == 1 + len(frames)  # the run's rows beside the copy, a header and a frame each
