"""The sweep of the HSV colour space in hue intervals, and detecting the colour (paper 1,
section III-A, figure 1), in either mode.

Each window's mask comes from the shared pass (`masks.py`); windows without enough pixels are
skipped, and overlapping windows whose occupied hue bins are the same reuse the first one's
result. Literal mode scores each window's contours by the paper's relative error
(`literal.py`); default mode by shape (`default.py`), then the blobs that could win by colour
contrast too (`contrast.py`), keeping the ``max_candidates`` best, and re-centres the chosen
interval on the ball's hues (`refine.py`). Default mode works on an image downscaled by
``work_scale`` for speed; contours are converted back to full-resolution pixels at the end.
Where it finds no ball there, it looks once more at full scale, at the small blobs only: a far
ball a few pixels across is blurred into its surroundings at the half scale (`small_ball`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np
from tracklens.pipelines.ball.acd.ballness import PatchScorer, default_scorer
from tracklens.pipelines.ball.acd.config import AcdConfig
from tracklens.pipelines.ball.acd.contrast import colour_scored
from tracklens.pipelines.ball.acd.default import default_candidates
from tracklens.pipelines.ball.acd.literal import literal_candidates
from tracklens.pipelines.ball.acd.masks import WindowTables, WorkFrame, window_tables, work_frame
from tracklens.pipelines.ball.acd.patches import candidate_patches
from tracklens.pipelines.ball.acd.refine import ball_s_floor, refined_interval
from tracklens.pipelines.ball.acd.result import AcdResult, Candidate
from tracklens.pipelines.ball.ground_plane import PinholeCamera


@dataclass(frozen=True)
class Sweep:
    """Every window's blobs (contours at the work scale) and what the selection needs."""

    tables: WindowTables
    frame: WorkFrame
    scale: float
    scores: np.ndarray  # best shape score per window, inf where no blob survived
    candidates: list[Candidate]
    alias: dict[int, int]  # window -> the earlier window with the same mask


def sweep_candidates(
    image_bgr: np.ndarray,
    config: AcdConfig,
    camera: PinholeCamera | None = None,
    ball_radius_m: float | None = None,
    s_floor: int | None = None,
) -> Sweep:
    """The paper's sweep: each hue window's mask, its contours, each scored by its mode's shape
    rule (the literal relative error, or `default.py`'s roundness, with the size prior in
    rules mode). `s_floor` replaces ``s_min`` (the grey scene's second sweep)."""
    window, step, scale = config.resolved()
    literal = config.mode == "literal"
    tables = window_tables(window, step)
    frame = work_frame(image_bgr, config, tables, scale, s_floor)
    min_area_work = config.min_area_px * scale * scale
    use_prior = camera is not None and ball_radius_m is not None and config.mode == "rules"

    scores = np.full(len(tables.intervals), np.inf)
    candidates: list[Candidate] = []
    seen: dict[tuple[int, ...], int] = {}
    alias: dict[int, int] = {}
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
    return Sweep(tables, frame, scale, scores, candidates, alias)


def detect_colour(
    image_bgr: np.ndarray,
    config: AcdConfig,
    camera: PinholeCamera | None = None,
    ball_radius_m: float | None = None,
    scorer: PatchScorer | None = None,
) -> AcdResult:
    """Sweep the hue circle and return the interval of the most ball-like blob.

    `camera` (whose intrinsics refer to this image's pixels) and `ball_radius_m` add the
    ground-plane size prior in rules mode; the others ignore them. `scorer` is the default
    mode's network (None: the shipped one).
    """
    sweep = sweep_candidates(image_bgr, config, camera, ball_radius_m)
    if config.mode == "default":
        scorer = scorer or default_scorer()
        found = _learned(image_bgr, config, sweep, scorer)
        if found.chosen is not None:
            return found
        # No ball at the paper's S floor: in a grey scene, a paler one (masks.py).
        if sweep.frame.grey_floor < sweep.frame.s_floor:
            floor = sweep.frame.grey_floor
            pale = _learned(
                image_bgr, config, sweep_candidates(image_bgr, config, s_floor=floor), scorer
            )
            if pale.chosen is not None:
                return pale
            found = pale
        threshold = small_threshold(config, scorer)
        if threshold is not None:
            small = small_ball(image_bgr, config, scorer, threshold)
            if small.chosen is not None:
                return small
        return found
    tables, frame, scale, scores = sweep.tables, sweep.frame, sweep.scale, sweep.scores
    candidates, alias = sweep.candidates, sweep.alias
    literal = config.mode == "literal"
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
                contour=to_full(c.contour, scale),
                holes=tuple(to_full(h, scale) for h in c.holes),
            )
            for c in candidates
        ]
    chosen = min(candidates, key=lambda c: c.score) if candidates else None
    return _result(image_bgr, config, sweep, candidates, chosen, refine=not literal)


def scored_blobs(
    image_bgr: np.ndarray, config: AcdConfig, sweep: Sweep, scorer: PatchScorer
) -> list[Candidate]:
    """The sweep's distinct blobs (the ``max_scored`` best shapes), each with the network's
    confidence, most confident first (score = 1 - confidence); contours at full resolution."""
    blobs = [
        replace(c, contour=to_full(c.contour, sweep.scale), holes=())
        for c in distinct_blobs(sweep.candidates)[: config.max_scored]
    ]
    meta = scorer.meta
    confidence = scorer.confidences(
        candidate_patches(image_bgr, blobs, meta.patch_size, meta.context, meta.background)
    )
    blobs = sorted(
        (
            replace(c, confidence=float(p), score=1.0 - float(p))
            for c, p in zip(blobs, confidence, strict=True)
        ),
        key=lambda c: c.score,
    )
    return blobs


def small_ball(
    image_bgr: np.ndarray, config: AcdConfig, scorer: PatchScorer, threshold: float
) -> AcdResult:
    """Beyond the paper, where the sweep found no ball: the blobs of radius ``small_radius_px``
    or less of a sweep at full scale, scored; the most confident is chosen at `threshold` or
    more."""
    full = replace(config, work_scale=1.0)
    sweep = sweep_candidates(image_bgr, full)
    small = [c for c in sweep.candidates if c.radius <= config.small_radius_px]
    return _learned(image_bgr, full, replace(sweep, candidates=small), scorer, threshold)


def small_threshold(config: AcdConfig, scorer: PatchScorer) -> float | None:
    """The small-ball pass's threshold: ``small_confidence`` where set, else the network's
    calibrated one; None where the pass is off (``small_radius_px = 0``, or neither)."""
    if config.small_radius_px <= 0.0:
        return None
    if config.small_confidence is not None:
        return config.small_confidence
    return scorer.meta.small_threshold


def _learned(
    image_bgr: np.ndarray,
    config: AcdConfig,
    sweep: Sweep,
    scorer: PatchScorer,
    threshold: float | None = None,
) -> AcdResult:
    """Default mode: the most confident blob wins if it reaches the threshold (None: the
    network's calibrated one), else the frame says "no ball" (chosen None)."""
    blobs = scored_blobs(image_bgr, config, sweep, scorer)
    meta = scorer.meta
    threshold = meta.threshold if threshold is None else threshold
    tables, scores = sweep.tables, sweep.scores
    index = {iv: i for i, iv in enumerate(tables.intervals)}
    scores[:] = np.inf
    for c in blobs:
        i = index[c.interval]
        scores[i] = min(scores[i], c.score)
    best = blobs[0] if blobs else None
    chosen = best if best is not None and best.confidence >= threshold else None
    return _result(
        image_bgr, config, sweep, blobs[: config.max_candidates], chosen, True, threshold
    )


def _result(
    image_bgr: np.ndarray,
    config: AcdConfig,
    sweep: Sweep,
    candidates: list[Candidate],
    chosen: Candidate | None,
    refine: bool,
    threshold: float | None = None,
) -> AcdResult:
    """The AcdResult of a mode's choice: the chosen interval refined where the mode does."""
    frame = sweep.frame
    refined = None
    if chosen is not None and refine and config.refine_interval:
        refined = refined_interval(frame.hsv, frame.foreground, chosen, config, sweep.scale)
    s_floor = None
    if chosen is not None and frame.grey_floor < config.s_min:  # is the ball paler than s_min?
        interval = chosen.interval if refined is None else refined
        pale = ball_s_floor(frame.hsv, chosen, interval, frame.grey_floor, config, sweep.scale)
        s_floor = pale if pale < config.s_min else None
    return AcdResult(
        mode=config.mode,
        intervals=sweep.tables.intervals,
        interval_scores=sweep.scores,
        candidates=tuple(candidates),
        chosen=chosen,
        foreground=foreground01(sweep.frame, image_bgr.shape[:2]),
        refined=refined,
        threshold=threshold,
        s_floor=s_floor,
    )


def foreground01(frame: WorkFrame, shape: tuple[int, ...]) -> np.ndarray:
    """The pixels the background removal kept, 0/1 at the image's (height, width)."""
    fg01 = cv2.threshold(frame.foreground, 0, 1, cv2.THRESH_BINARY)[1]
    if fg01.shape != shape:
        fg01 = cv2.resize(fg01, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)
    return fg01


def distinct_blobs(candidates: list[Candidate]) -> list[Candidate]:
    """One candidate per blob, best shape score first: overlapping windows trace the same blob
    several times (same centre within a few pixels, same size within ~20 %)."""
    kept: dict[tuple[int, int, int], Candidate] = {}
    for c in sorted(candidates, key=lambda c: c.score):
        cell = max(2.0, 0.25 * c.radius)
        key = (
            round(c.centre[0] / cell),
            round(c.centre[1] / cell),
            round(5.0 * math.log(c.radius)),
        )
        kept.setdefault(key, c)
    return list(kept.values())


def to_full(contour: np.ndarray, scale: float) -> np.ndarray:
    """Work-scale pixel coordinates back to full-resolution ones."""
    pts = contour.reshape(-1, 2)
    if scale == 1.0:
        return pts.astype(np.int32)
    return np.rint((pts + 0.5) / scale - 0.5).astype(np.int32)
