"""The learned scorer's training data: every real labelled image's ACD candidates, each labelled
ball / not ball / ignored, as patches, grouped by day for validation across days.

Sources (``../shared/data``; licences in its README):
- ``robocup_ml/<day>/<robot>/*.jpg`` with YOLO labels (class 0 the ball): one group per day;
- ``ball_videos/*.mp4`` with ``NAME.labels.csv`` (``frame,u,v,radius_px,visible``): one group per
  video, every `video_stride`-th frame.

A candidate is a ball when its centre lies in a ball box (within half the labelled radius of a
video label) and its radius is that of the box within a factor `RADIUS_RANGE`; it is not a ball
when its centre is outside every ball box grown by a quarter; anything between is left out (a
highlight inside the ball, a blob half on it).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.images import ball_boxes, find_labelled_images
from tracklens.app.eval.metrics import Box
from tracklens.pipelines.ball.acd import AcdConfig, Candidate
from tracklens.pipelines.ball.acd.patches import candidate_patches
from tracklens.pipelines.ball.acd.sweep import distinct_blobs, sweep_candidates

# the thresholds every calibration tries: 0.05 to 0.99, of two decimals
THRESHOLDS = tuple(float(t) for t in np.round(np.linspace(0.05, 0.99, 95), 2))
RADIUS_RANGE = (0.5, 1.7)  # a ball candidate's radius against the labelled ball's


@dataclass(frozen=True)
class Circle:
    """A labelled ball: centre and radius, px."""

    u: float
    v: float
    r: float

    @classmethod
    def of_box(cls, box: Box) -> Circle:
        """The ball of a label box: its centre, and half its longer side."""
        x0, y0, x1, y1 = box
        return cls((x0 + x1) / 2, (y0 + y1) / 2, max(x1 - x0, y1 - y0) / 2)


@dataclass(frozen=True)
class LabelledFrame:
    """One real image and its balls; `group` is its day (or video) for cross-day validation."""

    name: str
    group: str
    balls: tuple[Circle, ...]
    boxes: tuple[Box, ...]  # robocup ball boxes (empty: video)


def is_robocup_day(group: str) -> bool:
    """Whether a `LabelledFrame.group` is a RoboCup day (its folder's date, YYYYMMDD) rather
    than a video's half (NAME#a, NAME#b)."""
    return group.isdigit()


def robocup_frames(root: Path) -> Iterator[tuple[LabelledFrame, np.ndarray]]:
    """Every labelled image under `root` (robocup_ml), grouped by its day folder."""
    for item in find_labelled_images(root):
        image = cv2.imread(str(item.image))
        if image is None:
            raise ValueError(f"{item.image}: not a readable image")
        h, w = image.shape[:2]
        boxes = tuple(ball_boxes(item.labels, w, h))
        balls = tuple(Circle.of_box(box) for box in boxes)
        day = Path(item.session).parts[0]
        yield LabelledFrame(item.image.name, day, balls, boxes), image


LABEL_COLUMNS = ("frame", "u", "v", "radius_px", "visible")
# `visible` as people and tools write it (pandas writes a column of 0/1 with gaps as 1.0/0.0)
VISIBLE_WORDS = {"1": True, "1.0": True, "true": True, "yes": True,
                 "0": False, "0.0": False, "false": False, "no": False}  # fmt: skip


def read_video_labels(path: Path) -> dict[int, Circle | None]:
    """`frame,u,v,radius_px,visible` rows: the ball per frame (None where it is not visible).
    A ValueError names the line and what is wrong with it: a label misread would score every
    frame against the wrong truth, and say nothing."""
    labels: dict[int, Circle | None] = {}
    try:
        with path.open(
            newline="", encoding="utf-8-sig"
        ) as f:  # (-sig: a spreadsheet's byte-order mark)
            reader = csv.DictReader(f)
            missing = [c for c in LABEL_COLUMNS if c not in (reader.fieldnames or ())]
            if missing:
                raise ValueError(
                    f"{path}:1: expected the columns {','.join(LABEL_COLUMNS)}"
                    f" (missing: {', '.join(missing)})"
                )
            for n, row in enumerate(reader, start=2):
                frame, ball = _label_row(row, f"{path}:{n}")
                labels[frame] = ball
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a CSV text file ({','.join(LABEL_COLUMNS)})") from None
    return labels


def _label_row(row: dict[str, str], where: str) -> tuple[int, Circle | None]:
    visible = VISIBLE_WORDS.get((row["visible"] or "").strip().lower())
    if visible is None:
        raise ValueError(f"{where}: visible is {row['visible']!r}, expected 1 or 0")
    try:
        frame = int(row["frame"])
        ball = (
            Circle(float(row["u"]), float(row["v"]), float(row["radius_px"])) if visible else None
        )
    except (TypeError, ValueError):
        what = "frame,u,v,radius_px" if visible else "frame"
        raise ValueError(f"{where}: expected {what} as numbers") from None
    if frame < 0:
        raise ValueError(f"{where}: frame {frame} (frames count from 0)")
    if ball is not None and not (
        math.isfinite(ball.u) and math.isfinite(ball.v) and 0 < ball.r < math.inf
    ):
        raise ValueError(f"{where}: a visible ball needs finite u, v and a radius > 0")
    return frame, ball


def video_frames(
    video: Path, labels: Path, stride: int
) -> Iterator[tuple[LabelledFrame, np.ndarray]]:
    """Every `stride`-th labelled frame of `video`, grouped under the video's name."""
    wanted = read_video_labels(labels)
    cap = cv2.VideoCapture(str(video))
    if not cap.isOpened():
        raise ValueError(f"{video}: not a readable video")
    try:
        index = 0
        while True:
            ok, image = cap.read()
            if not ok:
                return
            if index in wanted and index % stride == 0:
                ball = wanted[index]
                balls = () if ball is None else (ball,)
                # Two groups a video, its first and second half, so that a fold can test on
                # one half of a video trained on the other (there is one labelled video).
                half = "a" if index < len(wanted) // 2 else "b"
                group = f"{video.stem}#{half}"
                frame = LabelledFrame(f"{video.stem}:{index}", group, balls, ())
                yield frame, image
            index += 1
    finally:
        cap.release()


def label_candidate(c: Candidate, frame: LabelledFrame) -> int | None:
    """1 ball, 0 not a ball, None ignored (see the module's docstring)."""
    u, v = c.centre
    lo, hi = RADIUS_RANGE
    if frame.boxes:
        for (x0, y0, x1, y1), ball in zip(frame.boxes, frame.balls, strict=True):
            if x0 <= u <= x1 and y0 <= v <= y1:
                return 1 if lo * ball.r <= c.radius <= hi * ball.r else None
            gx, gy = 0.25 * (x1 - x0), 0.25 * (y1 - y0)
            if x0 - gx <= u <= x1 + gx and y0 - gy <= v <= y1 + gy:
                return None
        return 0
    for ball in frame.balls:
        d = math.hypot(u - ball.u, v - ball.v)
        if d <= 0.5 * ball.r:
            return 1 if lo * ball.r <= c.radius <= hi * ball.r else None
        if d <= 1.5 * ball.r:
            return None
    return 0


@dataclass(frozen=True)
class ImageBlobs:
    """One image's distinct blobs as the learned mode scores them (at most ``max_scored``)."""

    name: str
    group: str
    has_ball: bool
    patches: np.ndarray  # (N, 4, S, S) uint8: BGR and the background channel (0 or 255)
    size: np.ndarray  # (N,) float32: the patches' constant size channel (`relative_size`)
    labels: np.ndarray  # (N,) uint8: 1 ball, 0 not, IGNORED
    hit: np.ndarray  # (N,) bool: chosen, this blob would be a hit (centre in a ball box)


IGNORED = 255


def image_blobs(
    image: np.ndarray, frame: LabelledFrame, config: AcdConfig, size: int, context: float
) -> ImageBlobs:
    """Every blob the learned mode would score on `image`, with its label."""
    # centres and radii are full-resolution already; the patch no longer needs the contour
    blobs = distinct_blobs(sweep_candidates(image, config).candidates)[: config.max_scored]
    labels = np.array(
        [IGNORED if (y := label_candidate(c, frame)) is None else y for c in blobs], np.uint8
    )
    patches = candidate_patches(image, blobs, size, context, config.background)
    pixels = patches[:, [0, 1, 2, 4]] + 0.5  # BGR and background, without the size channel
    as_bytes = np.clip(np.rint(pixels * 255.0), 0, 255).astype(np.uint8)
    return ImageBlobs(
        frame.name,
        frame.group,
        bool(frame.balls),
        as_bytes,
        patches[:, 3, 0, 0].copy(),
        labels,
        np.array([is_hit(c.centre, frame) for c in blobs], bool),
    )


def is_hit(centre: tuple[float, float], frame: LabelledFrame) -> bool:
    """The scoring rule: in a ball box (images), within one radius of the label (video)."""
    u, v = centre
    if frame.boxes:
        return any(x0 <= u <= x1 and y0 <= v <= y1 for x0, y0, x1, y1 in frame.boxes)
    return any(math.hypot(u - b.u, v - b.v) <= b.r for b in frame.balls)
