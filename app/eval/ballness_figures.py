"""The learned scorer's image-level figures (`tracklens train`): hits, false detections and the
ball ranked first, per day, across thresholds, and with the small-ball pass."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from tracklens.app.eval.ballness_data import ImageBlobs, is_robocup_day
from tracklens.app.eval.ballness_small import NO_PASS, Choice, as_written, counts


@dataclass(frozen=True)
class Counts:
    """Image-level figures of one group of images."""

    with_ball: int = 0
    hits: int = 0
    without_ball: int = 0
    false: int = 0  # images without a ball that got a detection
    ranked_first: int = 0  # images with a ball whose most confident blob is a hit (any threshold)

    def __add__(self, other: Counts) -> Counts:
        return Counts(
            self.with_ball + other.with_ball,
            self.hits + other.hits,
            self.without_ball + other.without_ball,
            self.false + other.false,
            self.ranked_first + other.ranked_first,
        )


def count(
    images: Sequence[ImageBlobs], confidences: Sequence[np.ndarray], threshold: float
) -> Counts:
    """Image-level hits and false detections at `threshold`."""
    total = Counts()
    for image, conf in zip(images, confidences, strict=True):
        best = int(np.argmax(conf)) if len(conf) else None
        chosen = best if best is not None and conf[best] >= threshold else None
        if image.has_ball:
            total += Counts(
                with_ball=1,
                hits=int(chosen is not None and image.hit[chosen]),
                ranked_first=int(best is not None and image.hit[best]),
            )
        else:
            total += Counts(without_ball=1, false=int(chosen is not None))
    return total


def by_source(
    images: Sequence[ImageBlobs], confidences: Sequence[np.ndarray], threshold: float
) -> dict[str, dict[str, int]]:
    """`count` at `threshold` of the RoboCup days and of the videos, apart."""
    out = {}
    for source, robocup in (("robocup", True), ("videos", False)):
        mine = [n for n, i in enumerate(images) if is_robocup_day(i.group) is robocup]
        c = count([images[n] for n in mine], [confidences[n] for n in mine], threshold)
        out[source] = c.__dict__
    return out


def small_pass_report(choices: Sequence[Choice], threshold: float, small: float) -> dict:
    """The RoboCup days' hits and false detections out of fold at `threshold`, without the
    small-ball pass and with it at `small`."""
    return {
        "small_threshold": as_written(small),
        "without": asdict(counts(choices, threshold, NO_PASS)),
        "with": asdict(counts(choices, threshold, small)),
    }


CURVE_THRESHOLDS = (0.5, 0.7, 0.8, 0.85, 0.9, 0.93, 0.95, 0.97, 0.99)


def format_curve(images: Sequence[ImageBlobs], confidences: Sequence[np.ndarray]) -> str:
    """The RoboCup days' hits and false detections at a row of thresholds, out of fold: what
    any calibration could have given, and what the calibrated thresholds cost."""
    mine = [n for n, i in enumerate(images) if is_robocup_day(i.group)]
    at = [
        count([images[n] for n in mine], [confidences[n] for n in mine], t)
        for t in CURVE_THRESHOLDS
    ]
    rows = [
        ("threshold", [f"{t:g}" for t in CURVE_THRESHOLDS]),
        (f"hits/{at[0].with_ball}", [str(c.hits) for c in at]),
        (f"false/{at[0].without_ball}", [str(c.false) for c in at]),
    ]
    return "\n".join(f"{name:<14}" + "".join(f"{v:>6}" for v in values) for name, values in rows)


def format_counts(per_group: dict[str, Counts]) -> str:
    head = f"{'day':<14} {'hits':>9} {'hit rate':>8} {'false':>7} {'ranked first':>12}"
    lines = [head, "-" * len(head)]
    robocup = {g: c for g, c in per_group.items() if is_robocup_day(g)}
    rows = [
        *sorted(per_group.items()),
        ("RoboCup", sum(robocup.values(), Counts())),
        ("all", sum(per_group.values(), Counts())),
    ]
    for group, c in rows:
        rate = c.hits / c.with_ball if c.with_ball else math.nan
        hits, false = f"{c.hits}/{c.with_ball}", f"{c.false}/{c.without_ball}"
        lines.append(f"{group:<14} {hits:>9} {rate:>8.1%} {false:>7} {c.ranked_first:>12}")
    return "\n".join(lines)
