"""The sweep's settings, for both modes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracklens.pipelines.ball.acd.hues import HUE_MAX

MODES = ("default", "rules", "literal")


@dataclass(frozen=True)
class AcdConfig:
    """Settings of the sweep. ``None`` means "the mode's own value" (see `resolved`)."""

    # "default" (the learned scorer, `ballness.py`), "rules" (hand-made shape and colour cues)
    # or "literal" (the paper, kept for comparison)
    mode: str = "default"
    background: tuple[str, ...] = ("green", "white")  # removed before the sweep (background.py)
    s_min: int = 60  # the fixed S and V bounds of every window (paper: "constant")
    v_min: int = 50
    s_max: int = 255
    v_max: int = 255
    blur_ksize: int = 5  # Gaussian blur at full resolution (scaled with work_scale)
    min_area_px: float = 12.0  # blobs under this many full-resolution px^2 are noise
    window: int | None = None  # hue window width: literal 10 (the paper), default 20
    step: int | None = None  # a window starts every `step` hues: literal 10, default 5
    work_scale: float | None = None  # the sweep's image scale: literal 1.0, default 0.5
    # Default and rules modes:
    evidence_area_px: float = 50.0  # A0: pseudo-area of the roundness prior (full-res px^2)
    prior_roundness: float = 0.4  # q0: roundness assumed for a blob too small to tell
    radius_log_sigma: float = 0.4  # spread of ln(r / r_expected) (about x1.5) with a camera
    radius_floor: float = 0.05  # the geometric factor never drops below this
    refine_interval: bool = True  # narrow the chosen window to the blob's own hues
    refine_quantiles: tuple[float, float] = (0.05, 0.95)
    refine_margin: int = 4  # hues added either side of the quantiles (shading and tint move them)
    refine_min_width: int = 10
    max_candidates: int = 64  # keep only this many best in `candidates` (not literal mode)
    open_ksize: int = 0  # default mode: opening of the foreground mask, full-res px (0: none;
    # on the RoboCup images a 3x3 opening cost 6 of 25 hits and saved no time)
    colour_evidence: bool = True  # default mode: the chroma and contrast factors
    contrast_ref: float = 160.0  # 8-bit Lab distance to the ring at and above which it is 1
    chroma_ref: float = 0.0  # mean S V / 255 at and above which a chroma factor is 1 (0: none;
    # it helped on the RoboCup images only with a weaker contrast measure, and failed ball2)
    colour_power: float = 1.0  # the colour factor is raised to this (its weight against shape)
    # At most this many distinct blobs get their contrast (rules) or the network (default), the
    # best shapes first: a time bound (on the RoboCup images the ball is among the 256 best of
    # the 842 blobs of a median image in 95 % of them).
    max_scored: int = 256
    ring_frac: float = 0.5  # ring width, a fraction of the blob's radius (at least 2 work px)

    def resolved(self) -> tuple[int, int, float]:
        """(window, step, work_scale) for this mode."""
        if self.mode not in MODES:
            raise ValueError(f"unknown ACD mode {self.mode!r} (one of {', '.join(MODES)})")
        literal = self.mode == "literal"
        window = self.window if self.window is not None else (10 if literal else 20)
        step = self.step if self.step is not None else (10 if literal else 5)
        scale = self.work_scale if self.work_scale is not None else (1.0 if literal else 0.5)
        quantum = math.gcd(window, step)
        if not 0 < window <= HUE_MAX or HUE_MAX % quantum or not 0.0 < scale <= 1.0:
            raise ValueError(f"bad sweep: window {window}, step {step}, scale {scale}")
        return window, step, scale
