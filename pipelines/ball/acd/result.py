"""What the sweep returns: its candidates (one per blob and window) and its result."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from tracklens.pipelines.ball.acd.hues import HueInterval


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
    # Added (default mode's cues; nan / None in literal mode):
    pixel_area: float = math.nan  # pixels of the blob, holes subtracted, px^2
    fill_ratio: float = math.nan  # pixel_area / (pi (r + 1/2)^2), 1 for a disk
    solidity: float = math.nan  # pixel_area / convex hull pixel area
    expected_radius_px: float | None = None  # prior's semi-major axis there (with a camera)
    chroma: float = math.nan  # mean S V / 255 of the blob's pixels (work image)
    contrast: float = math.nan  # Lab distance between the blob's mean colour and its ring's
    colour_factor: float = math.nan  # min(1, contrast / contrast_ref) (x the chroma factor)
    holes: tuple[np.ndarray, ...] = field(default=(), repr=False)  # outlines of its holes
    confidence: float = math.nan  # learned mode: the network's P(ball) (`ballness.py`)


@dataclass(frozen=True)
class AcdResult:
    mode: str  # "literal" or "default"
    intervals: tuple[HueInterval, ...]  # the intervals swept, in order
    interval_scores: np.ndarray  # best score per interval, inf where no candidate survived
    candidates: tuple[Candidate, ...]  # every surviving candidate of the sweep
    chosen: Candidate | None  # the winner, None when nothing survived
    foreground: np.ndarray = field(repr=False)  # uint8 0/1, pixels left after background removal
    # Added: the chosen blob's own hue range (default mode), which `interval` then returns.
    refined: HueInterval | None = None
    # Learned mode: the calibrated confidence threshold; below it the frame says "no ball".
    threshold: float | None = None
    # Default mode, in a grey scene (`masks.saturation_floor`), a ball paler than ``s_min``:
    # the S floor its colour is tracked at (`refine.ball_s_floor`). None: s_min.
    s_floor: int | None = None

    @property
    def interval(self) -> HueInterval | None:
        """The interval the ODM should threshold on: the refined one when there is one."""
        if self.refined is not None:
            return self.refined
        return None if self.chosen is None else self.chosen.interval
