"""The sweep of the HSV colour space in hue intervals, and detecting the colour (paper 1,
section III-A, figure 1), in either mode.

Each window's mask comes from the shared pass (`masks.py`); windows without enough pixels are
skipped, and overlapping windows whose occupied hue bins are the same reuse the first one's
result. Literal mode scores each window's contours by the paper's relative error
(`literal.py`); default mode by shape (`default.py`), then the blobs that could win by colour
contrast too (`contrast.py`), keeping the ``max_candidates`` best, and re-centres the chosen
interval on the blob's hues (`refine.py`). Default mode works on an image downscaled by
``work_scale`` for speed; contours are converted back to full-resolution pixels at the end.
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.config import AcdConfig
from tracklens.pipelines.ball.acd.contrast import colour_scored
from tracklens.pipelines.ball.acd.default import default_candidates
from tracklens.pipelines.ball.acd.literal import literal_candidates
from tracklens.pipelines.ball.acd.masks import window_tables, work_frame
from tracklens.pipelines.ball.acd.refine import refined_interval
from tracklens.pipelines.ball.acd.result import AcdResult, Candidate
from tracklens.pipelines.ball.ground_plane import PinholeCamera


def detect_colour(
    image_bgr: np.ndarray,
    config: AcdConfig,
    camera: PinholeCamera | None = None,
    ball_radius_m: float | None = None,
) -> AcdResult:
    """Sweep the hue circle and return the interval of the most ball-like blob.

    `camera` (whose intrinsics refer to this image's pixels) and `ball_radius_m` add the
    ground-plane size prior in default mode; literal mode ignores them.
    """
    window, step, scale = config.resolved()
    literal = config.mode == "literal"
    tables = window_tables(window, step)
    frame = work_frame(image_bgr, config, tables, scale)
    min_area_work = config.min_area_px * scale * scale
    use_prior = camera is not None and ball_radius_m is not None and not literal

    scores = np.full(len(tables.intervals), np.inf)
    candidates: list[Candidate] = []
    seen: dict[tuple[int, ...], int] = {}
    alias: dict[int, int] = {}  # window -> the earlier window with the same mask
    for i, (iv, lut, wbins) in enumerate(
        zip(tables.intervals, tables.window_luts, tables.window_bins, strict=True)
    ):
        if frame.hist[wbins].sum() < min_area_work:
            continue
        # Overlapping windows whose occupied bins are the same give the same mask: reuse it.
        occupied = tuple(int(b) for b in wbins if frame.hist[b] > 0)
        if occupied in seen:
            scores[i] = scores[seen[occupied]]
            alias[i] = seen[occupied]
            continue
        seen[occupied] = i
        mask = cv2.LUT(frame.bins, lut)
        if literal:
            found = literal_candidates(mask, iv, config.min_area_px, scale)
        else:
            found = default_candidates(
                mask, iv, config, scale, camera if use_prior else None, ball_radius_m
            )
        if found:
            scores[i] = min(c.score for c in found)
            candidates.extend(found)

    if not literal:
        if config.colour_evidence and candidates:
            candidates = colour_scored(candidates, frame.bgr, frame.hsv, scale, config)
            # A window's best is now its best colour-scored blob; a window none of whose blobs
            # needed scoring keeps its shape score, a lower bound.
            index = {iv: i for i, iv in enumerate(tables.intervals)}
            rescored: dict[int, float] = {}
            for c in candidates:
                i = index[c.interval]
                rescored[i] = min(rescored.get(i, math.inf), c.score)
            for i, sc in rescored.items():
                scores[i] = sc
            for i, j in alias.items():
                scores[i] = scores[j]
        candidates = sorted(candidates, key=lambda c: c.score)[: config.max_candidates]
    if scale != 1.0:  # contours were kept at the work scale: convert the survivors only
        candidates = [
            replace(
                c,
                contour=_to_full(c.contour, scale),
                holes=tuple(_to_full(h, scale) for h in c.holes),
            )
            for c in candidates
        ]
    chosen = min(candidates, key=lambda c: c.score) if candidates else None
    refined = None
    if chosen is not None and not literal and config.refine_interval:
        refined = refined_interval(frame.hsv, frame.foreground, chosen, config, scale)
    fg01 = cv2.threshold(frame.foreground, 0, 1, cv2.THRESH_BINARY)[1]
    if scale != 1.0:
        fg01 = cv2.resize(
            fg01, (image_bgr.shape[1], image_bgr.shape[0]), interpolation=cv2.INTER_NEAREST
        )
    return AcdResult(
        mode=config.mode,
        intervals=tables.intervals,
        interval_scores=scores,
        candidates=tuple(candidates),
        chosen=chosen,
        foreground=fg01,
        refined=refined,
    )


def _to_full(contour: np.ndarray, scale: float) -> np.ndarray:
    """Work-scale pixel coordinates back to full-resolution ones."""
    pts = contour.reshape(-1, 2)
    if scale == 1.0:
        return pts.astype(np.int32)
    return np.rint((pts + 0.5) / scale - 0.5).astype(np.int32)
