"""`tracklens eval-images`: ACD scored on a folder of YOLO-labelled images (the robocup_ml layout).

Each image `NAME.jpg` (or .png) has `NAME.txt` beside it, one `class cx cy w h` line per object,
normalised to the image size; class 0 is the ball; an image without one, among images with
one, has no object (YOLO's convention). A folder may hold several sessions (any depth): each
folder with images is one session. A hit is an image whose chosen blob's centre lies in a ball
box; any other chosen blob is a false detection.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.metrics import Box, HitCounts, point_in_box, score_detections
from tracklens.pipelines.ball.acd import AcdConfig, AcdResult, detect_colour
from tracklens.pipelines.ball.exposure import ExposureConfig, exposed, exposure

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")
BALL_CLASS = 0
MODES: dict[str, AcdConfig] = {
    "literal": AcdConfig(mode="literal"),
    "rules": AcdConfig(mode="rules"),
    "default": AcdConfig(),
}


@dataclass(frozen=True)
class LabelledImage:
    image: Path
    labels: Path | None  # None: no label file, in a session with some (YOLO's "no object")
    session: str  # the image's folder, relative to the root


def find_labelled_images(root: Path) -> list[LabelledImage]:
    """Every image of a labelled session under `root`, in path order.

    A session is labelled when any of its images has a label file beside it. An image of such a
    session without one has no object in it, as YOLO takes it (robocup_ml has one, and its
    README counts it among the images without a ball); a session without any label file is not
    annotated at all, and is left out."""
    if not root.is_dir():
        raise ValueError(f"{root}: not a folder")
    sessions: dict[Path, list[Path]] = {}
    for path in sorted(root.rglob("*")):
        if path.suffix.lower() in IMAGE_SUFFIXES and path.is_file():
            sessions.setdefault(path.parent, []).append(path)
    found = []
    for folder, images in sessions.items():
        labels = [p.with_suffix(".txt") for p in images]
        if not any(label.is_file() for label in labels):
            continue
        session = str(folder.relative_to(root)) if folder != root else "."
        for image, label in zip(images, labels, strict=True):
            found.append(LabelledImage(image, label if label.is_file() else None, session))
    if not found:
        raise ValueError(
            f"{root}: no labelled images (expected NAME.jpg or NAME.png with NAME.txt beside it)"
        )
    return sorted(found, key=lambda i: i.image)


def ball_boxes(label_file: Path | None, width: int, height: int) -> list[Box]:
    """The ball boxes (x0, y0, x1, y1) px of a YOLO label file (None: no file, no ball)."""
    boxes: list[Box] = []
    if label_file is None:
        return boxes
    for n, line in enumerate(label_file.read_text().splitlines(), start=1):
        parts = line.split()
        if not parts:
            continue
        try:
            if len(parts) < 5:
                raise ValueError
            cls = int(parts[0])
            cx, cy, w, h = (float(p) for p in parts[1:5])
        except ValueError:
            raise ValueError(
                f"{label_file}:{n}: expected 'class cx cy w h', got {line!r}"
            ) from None
        if cls == BALL_CLASS:
            boxes.append(
                (
                    (cx - w / 2) * width,
                    (cy - h / 2) * height,
                    (cx + w / 2) * width,
                    (cy + h / 2) * height,
                )
            )
    return boxes


@dataclass(frozen=True)
class CandidateScore:
    """One scored candidate of an image: where, how big, and its mode's score."""

    centre: tuple[float, float]
    radius: float
    score: float  # the mode's ranking score, lower is better
    confidence: float | None  # the learned scorer's P(ball) (None in the other modes)


@dataclass(frozen=True)
class ImageOutcome:
    """One image under one ACD mode."""

    name: str
    session: str
    boxes: list[Box]
    chosen: tuple[float, float] | None  # the chosen blob's centre
    chosen_radius: float | None
    confidence: float | None  # the chosen blob's (learned mode)
    candidates: list[CandidateScore]
    ms: float
    path: str = ""  # the image file

    @property
    def verdict(self) -> str:
        """hit (chosen in a ball box), miss (a ball, not chosen), false (chosen, no ball), or
        no ball (none there, none chosen)."""
        if self.boxes:
            inside = self.chosen is not None and any(
                point_in_box(self.chosen, b) for b in self.boxes
            )
            return "hit" if inside else "miss"
        return "false" if self.chosen is not None else "no ball"


def run_acd(image: np.ndarray, config: AcdConfig) -> tuple[AcdResult, float]:
    """The ACD result and its cost in ms of the process's CPU time (the machine is shared), on
    the image brought up first where it is underexposed, as the ball run does."""
    t0 = time.process_time()
    seen = exposure(image, ExposureConfig(), brightening=False)
    result = detect_colour(exposed(image, seen.gain), config)
    return result, 1e3 * (time.process_time() - t0)


def _finite(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def outcomes(
    images: list[LabelledImage], config: AcdConfig, tick: Callable[[], None] | None = None
) -> list[ImageOutcome]:
    out = []
    for item in images:
        image = cv2.imread(str(item.image))
        if image is None:
            raise ValueError(f"{item.image}: not a readable image")
        h, w = image.shape[:2]
        result, ms = run_acd(image, config)
        chosen = result.chosen
        out.append(
            ImageOutcome(
                item.image.name,
                item.session,
                ball_boxes(item.labels, w, h),
                None if chosen is None else chosen.centre,
                None if chosen is None else chosen.radius,
                None if chosen is None else _finite(chosen.confidence),
                [
                    CandidateScore(c.centre, c.radius, c.score, _finite(c.confidence))
                    for c in result.candidates
                ],
                ms,
                str(item.image),
            )
        )
        if tick is not None:
            tick()
    return out


def summarise(results: list[ImageOutcome]) -> dict:
    counts: HitCounts = score_detections(
        [[] if r.chosen is None else [r.chosen] for r in results], [r.boxes for r in results]
    )
    return {
        **asdict(counts),
        "hit_rate": counts.hit_rate,
        "false_per_image": counts.false_per_image,
        "ms_per_image": float(np.mean([r.ms for r in results])) if results else None,
    }


def score_folder(
    root: Path, tick: Callable[[], None] | None = None
) -> tuple[dict, dict[str, list[ImageOutcome]]]:
    """Per mode: the totals and each session's figures; and every image's outcome."""
    images = find_labelled_images(root)
    report: dict = {"root": str(root), "images": len(images), "modes": {}}
    per_image: dict[str, list[ImageOutcome]] = {}
    for mode, config in MODES.items():
        results = per_image[mode] = outcomes(images, config, tick)
        sessions = sorted({r.session for r in results})
        report["modes"][mode] = {
            "total": summarise(results),
            "sessions": {s: summarise([r for r in results if r.session == s]) for s in sessions},
        }
    return report, per_image


def outcome_line(mode: str, r: ImageOutcome) -> dict:
    """One JSON line of `images.jsonl`."""
    return {
        "image": r.path or r.name,
        "session": r.session,
        "mode": mode,
        "verdict": r.verdict,
        "chosen": None if r.chosen is None else [round(r.chosen[0], 2), round(r.chosen[1], 2)],
        "radius": None if r.chosen_radius is None else round(r.chosen_radius, 2),
        "confidence": None if r.confidence is None else round(r.confidence, 4),
        "ball_boxes": [[round(v, 1) for v in b] for b in r.boxes],
        "candidates": len(r.candidates),
        "ms": round(r.ms, 2),
    }


def format_table(report: dict) -> str:
    head = f"{'session':<24} {'mode':<8} {'hits':>9} {'hit rate':>8} {'false/img':>9} {'ms/img':>7}"
    lines = [head, "-" * len(head)]
    for mode, m in report["modes"].items():
        for session, s in [*m["sessions"].items(), ("all", m["total"])]:
            lines.append(
                f"{session:<24} {mode:<8} {s['hits']:>4}/{s['with_ball']:<4} "
                f"{s['hit_rate']:>8.1%} {s['false_per_image']:>9.2f} {s['ms_per_image']:>7.1f}"
            )
    return "\n".join(lines)
