"""Automatic colour detection (ACD), paper 1 section III-A and its figure 1.

(Result types fixed here; the detector itself is being written.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

HUE_MAX = 180  # OpenCV's 8-bit hue runs 0..179


@dataclass(frozen=True)
class HueInterval:
    """An inclusive OpenCV hue interval; lo > hi wraps through 180 (reds)."""

    lo: int
    hi: int

    def contains(self, hue: float) -> bool:
        h = hue % HUE_MAX
        return self.lo <= h <= self.hi if self.lo <= self.hi else (h >= self.lo or h <= self.hi)

    @property
    def centre(self) -> float:
        width = (self.hi - self.lo) % HUE_MAX
        return (self.lo + width / 2.0) % HUE_MAX

    def __str__(self) -> str:
        return f"{self.lo}-{self.hi}"


@dataclass(frozen=True)
class Candidate:
    """One contour of one hue interval, scored against its minimum enclosing circle."""

    interval: HueInterval
    contour: np.ndarray  # (N, 2) int32 pixel coordinates
    centre: tuple[float, float]  # enclosing circle centre (u, v), px
    radius: float  # enclosing circle radius, px
    area: float  # contour area, px^2
    relative_error: float  # the paper's |pi r^2 - A| / A
    score: float  # the mode's ranking score, lower is better (literal: relative_error)


@dataclass(frozen=True)
class AcdResult:
    mode: str  # "literal" or "default"
    intervals: tuple[HueInterval, ...]  # the intervals swept, in order
    interval_scores: np.ndarray  # best score per interval, inf where no candidate survived
    candidates: tuple[Candidate, ...]  # every surviving candidate of the sweep
    chosen: Candidate | None  # the winner, None when nothing survived
    foreground: np.ndarray = field(repr=False)  # uint8 0/1, pixels left after background removal

    @property
    def interval(self) -> HueInterval | None:
        return None if self.chosen is None else self.chosen.interval
