"""The sweep's settings, for both modes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracklens.pipelines.ball.acd.hues import HUE_MAX
from tracklens.pipelines.ranges import ranged

MODES = ("default", "rules", "literal")


@dataclass(frozen=True)
class AcdConfig:
    """Settings of the sweep. ``None`` means "the mode's own value" (see `resolved`)."""

    # "default" (the learned scorer, `ballness.py`), "rules" (hand-made shape and colour cues)
    # or "literal" (the paper, kept for comparison)
    mode: str = "default"
    # default mode: the scorer's .onnx, its .json beside it (`make train --out`); "": the shipped
    model: str = ""
    background: tuple[str, ...] = ("green", "white")  # removed before the sweep (background.py)
    # the fixed S and V bounds of every window (paper: "constant")
    s_min: int = ranged(60, ge=0, le=255)
    v_min: int = ranged(50, ge=0, le=255)
    s_max: int = ranged(255, ge=0, le=255)
    # Default mode: where the sweep at s_min finds no ball in a grey scene, it sweeps again
    # with the S floor at `grey_scene_factor` times the frame's median S, never under
    # `s_min_grey` (`masks.saturation_floor`)
    s_min_grey: int = ranged(30, ge=0, le=255)
    grey_scene_factor: float = ranged(3.0, ge=0)
    # ... and in a grey scene a ball paler than s_min (found by either sweep) is tracked from
    # this quantile of its pixels' S (`refine.ball_s_floor`)
    ball_s_quantile: float = ranged(0.2, ge=0, le=1)
    v_max: int = ranged(255, ge=0, le=255)
    blur_ksize: int = ranged(5, ge=0, le=99)  # Gaussian blur at full resolution (x work_scale)
    min_area_px: float = 12.0  # blobs under this many full-resolution px^2 are noise
    # hue window width: literal 10 (the paper), default 20
    window: int | None = ranged(None, gt=0, le=180)
    # a window starts every `step` hues: literal 10, default 5
    step: int | None = ranged(None, gt=0, le=180)
    # the sweep's image scale: literal 1.0, default 0.5
    work_scale: float | None = ranged(None, gt=0, le=1)
    # Default and rules modes:
    evidence_area_px: float = 50.0  # A0: pseudo-area of the roundness prior (full-res px^2)
    prior_roundness: float = ranged(0.4, ge=0, le=1)  # q0: roundness of a blob too small to tell
    # spread of ln(r / r_expected) (about x1.5) with a camera
    radius_log_sigma: float = ranged(0.4, gt=0)
    radius_floor: float = ranged(0.05, ge=0, le=1)  # the geometric factor never drops below this
    refine_interval: bool = True  # re-centre the chosen window on the ball's hues (refine.py)
    refine_quantiles: tuple[float, float] = ranged((0.05, 0.95), ge=0, le=1)
    refine_margin: int = 4  # hues added either side of the quantiles (shading and tint move them)
    refine_min_width: int = 10
    # keep only this many best in `candidates` (not literal mode)
    max_candidates: int = ranged(64, gt=0)
    # default mode: opening of the foreground mask, full-res px (0: none; on the RoboCup images
    # a 3x3 opening cost 6 of 25 hits and saved no time)
    open_ksize: int = ranged(0, ge=0, le=99)
    colour_evidence: bool = True  # default mode: the chroma and contrast factors
    # 8-bit Lab distance to the ring at and above which it is 1
    contrast_ref: float = ranged(160.0, gt=0)
    chroma_ref: float = 0.0  # mean S V / 255 at and above which a chroma factor is 1 (0: none;
    # it helped on the RoboCup images only with a weaker contrast measure, and failed ball2)
    colour_power: float = 1.0  # the colour factor is raised to this (its weight against shape)
    # At most this many distinct blobs get their contrast (rules) or the network (default), the
    # best shapes first: a time bound (on the RoboCup images the ball is among the 256 best of
    # the 842 blobs of a median image in 95 % of them).
    max_scored: int = 256
    # Default mode: where the sweep finds no ball, the blobs of this radius (full-resolution px)
    # or less of a sweep at full scale are scored too (0: not), and the most confident is the
    # ball at `small_confidence` or more (None: the network's calibrated ``small_threshold``,
    # `app.eval.ballness_small`). A ball a few pixels across, far off, is blurred into its
    # surroundings at the half scale (RoboCup: 33 of the 51 images whose ball no blob offered,
    # balls of radius 4-7 px on the carpet).
    small_radius_px: float = ranged(10.0, ge=0)
    small_confidence: float | None = ranged(None, ge=0, le=1)
    # ring width, a fraction of the blob's radius (at least 2 work px)
    ring_frac: float = ranged(0.5, gt=0)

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
