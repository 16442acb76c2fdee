"""`eval-video`'s contact sheet: streaks of misses and false detections, each drawn at its first
frame as the run saw it."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import Circle
from tracklens.app.eval.image_views import TILE
from tracklens.app.eval.video import FrameVerdict
from tracklens.app.eval.video_views import bad_streaks, contact_sheet

BALL = Circle(320, 240, 30)


def _verdict(frame: int, kind: str) -> FrameVerdict:
    """A frame whose verdict is `kind`: hit, miss, false or no ball."""
    label = None if kind in ("false", "no ball") else BALL
    detection = {"hit": BALL, "miss": None, "false": BALL, "no ball": None}[kind]
    return FrameVerdict(frame, label, detection, "tracking", None, False)


def test_streaks_are_consecutive_frames_of_one_bad_verdict() -> None:
    kinds = ["hit", "miss", "miss", "false", "false", "hit", "miss", "no ball", "miss"]
    verdicts = [_verdict(i, k) for i, k in enumerate(kinds)]
    verdicts.append(_verdict(11, "miss"))  # frame 10 unlabelled: a new streak
    streaks = bad_streaks(verdicts)
    assert [(s.verdict, s.first.frame, s.frames) for s in streaks] == [
        ("miss", 1, 2),
        ("false", 3, 2),
        ("miss", 6, 1),
        ("miss", 8, 1),
        ("miss", 11, 1),
    ]
    assert [v.verdict for v in verdicts[:4]] == ["hit", "miss", "miss", "false"]


def _video(path: Path, frames: int) -> Path:
    """Frames whose top half is white and bottom half black."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    image = np.zeros((480, 640, 3), np.uint8)
    image[:240] = 255
    for _ in range(frames):
        writer.write(image)
    writer.release()
    return path


def test_the_sheet_shows_the_longest_streaks_turned_as_the_run_saw_them(tmp_path) -> None:
    video = _video(tmp_path / "v.avi", 12)
    kinds = ["miss", "hit", "miss", "miss", "miss", "hit", "false", "false", "hit", "miss"]
    verdicts = [_verdict(i, k) for i, k in enumerate(kinds)]
    upright, turned = tmp_path / "upright.png", tmp_path / "turned.png"
    assert contact_sheet(video, bad_streaks(verdicts), 0, upright, columns=1, max_tiles=2) == 2
    assert contact_sheet(video, bad_streaks(verdicts), 180, turned, columns=1, max_tiles=2) == 2
    sheet = cv2.imread(str(upright))
    assert sheet.shape[0] == 2 * TILE  # the two longest streaks (2-4, 6-7), one a row
    top, bottom = sheet[TILE // 4, 10], sheet[3 * TILE // 4, 10]  # the first tile's frame
    assert top.mean() > 200 and bottom.mean() < 50
    turned_sheet = cv2.imread(str(turned))
    assert turned_sheet[TILE // 4, 10].mean() < 50  # upside down: black on top
    assert contact_sheet(video, bad_streaks([_verdict(0, "hit")]), 0, tmp_path / "none.png") == 0
    assert not (tmp_path / "none.png").exists()


def test_a_detection_without_a_radius_is_drawn_small(tmp_path) -> None:
    video = _video(tmp_path / "v.avi", 2)
    unsized = FrameVerdict(1, None, Circle(320, 240, float("nan")), "coasting", None, False)
    assert unsized.verdict == "false"
    sheet = tmp_path / "sheet.png"
    assert contact_sheet(video, bad_streaks([_verdict(0, "hit"), unsized]), 0, sheet) == 1
    assert cv2.imread(str(sheet)) is not None
