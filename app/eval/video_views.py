"""What `tracklens eval-video` shows besides its figures: a contact sheet PNG of the video's
misses and false detections, drawn on its own frames.

Neighbouring frames are near copies, so a tile stands for a streak: consecutive labelled frames
with the same verdict, shown at the streak's first frame with its length. A tile is the frame
(the label's circle green, the run's detection magenta) beside a zoom on the label, or on the
false detection.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.ballness_data import Circle
from tracklens.app.eval.image_views import TILE, write_grid, zoom_panel
from tracklens.app.eval.video import FrameVerdict
from tracklens.app.sources.upright import upright_image

LABEL_BGR = (0, 220, 0)
DETECTION_BGR = (255, 0, 255)
MAX_TILES = 48  # the longest streaks, shown in the video's order


@dataclass(frozen=True)
class Streak:
    """Consecutive labelled frames with one bad verdict (miss or false)."""

    verdict: str
    first: FrameVerdict
    last_frame: int

    @property
    def frames(self) -> int:
        return self.last_frame - self.first.frame + 1


def bad_streaks(verdicts: Sequence[FrameVerdict]) -> list[Streak]:
    """The streaks of misses and of false detections, in the video's order."""
    streaks: list[Streak] = []
    for v in verdicts:
        if v.verdict not in ("miss", "false"):
            continue
        last = streaks[-1] if streaks else None
        if last is not None and last.verdict == v.verdict and last.last_frame == v.frame - 1:
            streaks[-1] = Streak(v.verdict, last.first, v.frame)
        else:
            streaks.append(Streak(v.verdict, v, v.frame))
    return streaks


def _circle(image: np.ndarray, c: Circle, colour: tuple[int, int, int], thick: int) -> None:
    """`c` drawn, at 2 px where its radius is under that or unknown (a row without one)."""
    radius = max(2, round(c.r)) if math.isfinite(c.r) else 2
    cv2.circle(image, (round(c.u), round(c.v)), radius, colour, thick)


def _tile(image: np.ndarray, s: Streak) -> np.ndarray:
    """The frame, scaled to TILE rows, beside a TILE x TILE zoom on the label or detection."""
    v = s.first
    thick = max(1, round(max(image.shape[:2]) / 300))
    if v.label is not None:
        _circle(image, v.label, LABEL_BGR, thick)
    if v.detection is not None:
        _circle(image, v.detection, DETECTION_BGR, thick)
    h, w = image.shape[:2]
    whole = cv2.resize(image, (round(w * TILE / h), TILE), interpolation=cv2.INTER_AREA)
    focus = v.label if v.label is not None else v.detection
    assert focus is not None  # a miss has a label, a false detection a detection
    zoom = zoom_panel(image, (focus.u, focus.v), int(max(24, 4 * focus.r)))
    tile = np.hstack([whole, zoom])
    span = f"{v.frame}" if s.frames == 1 else f"{v.frame}-{s.last_frame} ({s.frames} frames)"
    text = f"{s.verdict} {span} {v.state}"
    if v.confidence is not None:
        text += f" p={v.confidence:.2f}"
    cv2.rectangle(tile, (0, 0), (tile.shape[1], 16), (0, 0, 0), -1)
    cv2.putText(tile, text, (3, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1)
    return tile


def contact_sheet(
    video: Path,
    streaks: Sequence[Streak],
    turn_deg: int,
    path: Path,
    columns: int = 2,
    max_tiles: int = MAX_TILES,
) -> int:
    """Write a PNG of the `max_tiles` longest of `streaks` (`bad_streaks`), each at its first
    frame (turned upright as the run saw it); returns how many it shows (0: no file)."""
    if not streaks:
        return 0
    longest = sorted(streaks, key=lambda s: s.frames, reverse=True)[:max_tiles]
    shown = sorted(longest, key=lambda s: s.first.frame)
    at = {s.first.frame: s for s in shown}
    tiles: list[np.ndarray] = []
    capture = cv2.VideoCapture(str(video))
    try:
        frame = 0
        while len(tiles) < len(shown):
            ok, image = capture.read()
            if not ok:
                break
            if frame in at:
                tiles.append(_tile(upright_image(image, turn_deg), at[frame]))
            frame += 1
    finally:
        capture.release()
    if not tiles:
        raise ValueError(f"{video}: none of the frames to show could be read")
    write_grid(tiles, columns, path)
    return len(tiles)
