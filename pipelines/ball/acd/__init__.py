"""Automatic colour detection (ACD), paper 1 section III-A and its figure 1.

Two modes share one pass over the frame (`masks.py`: blur, one HSV conversion, one foreground
mask, the hue quantised once; each hue window's mask is a lookup on it) and one sweep
(`sweep.py`):

- ``"literal"``: the paper (`literal.py`). 5x5 blur at full resolution; the named background
  colours removed; 18 disjoint windows of 10 hues with fixed S and V bounds; external contours
  per window; contours under ``min_area_px`` dropped; the least relative error
  ``|pi r^2 - A| / A`` between the contour area A and its minimum enclosing circle (radius r)
  wins.
- ``"default"``: the same sweep (overlapping windows of 20 hues every 5, 36 windows wrapping
  through 180 for reds, on the image downscaled by ``work_scale``), then each distinct blob (the
  ``max_scored`` best by shape) scored by a small CNN trained on real images (`ballness.py`, its
  patch `patches.py`): P(ball) from shape, shading, texture and size, not from which colour the
  ball was on the training days. The most confident blob wins if it reaches the calibrated
  threshold; else the frame says "no ball" (``chosen`` None). The chosen interval is re-centred
  on the hues inside the blob's enclosing circle (`refine.py`). In a grey scene the paper's
  fixed S floor comes down (`masks.saturation_floor`): where the sweep at ``s_min`` finds no
  ball, a second sweep looks for a paler one, and a ball paler than ``s_min`` is tracked from
  its own pixels' S (`refine.ball_s_floor`, `AcdResult.s_floor`).
- ``"rules"``: the same sweep with hand-made cues measured on the real images: each blob scored
  by roundness with its evidence and the ground-plane size prior (`default.py`) times its colour
  contrast with a ring round it (`contrast.py`). Always chooses something.

`consensus` (`consensus.py`) is a helper for agreement over several frames. The settings are
`AcdConfig` (`config.py`), the hue intervals `HueInterval` (`hues.py`) and the outputs
`Candidate` and `AcdResult` (`result.py`).
"""

from tracklens.pipelines.ball.acd.config import MODES, AcdConfig
from tracklens.pipelines.ball.acd.consensus import consensus
from tracklens.pipelines.ball.acd.default import blob_roundness, blob_shape
from tracklens.pipelines.ball.acd.hues import (
    HUE_MAX,
    HueInterval,
    hue_distance,
    hue_windows,
    overlaps,
    same_colour,
)
from tracklens.pipelines.ball.acd.masks import blurred_hsv
from tracklens.pipelines.ball.acd.result import AcdResult, Candidate
from tracklens.pipelines.ball.acd.sweep import detect_colour

__all__ = [
    "HUE_MAX",
    "MODES",
    "AcdConfig",
    "AcdResult",
    "Candidate",
    "HueInterval",
    "blob_roundness",
    "blob_shape",
    "blurred_hsv",
    "consensus",
    "detect_colour",
    "hue_distance",
    "hue_windows",
    "overlaps",
    "same_colour",
]
