"""The small-ball pass's threshold (beyond the paper), calibrated out of fold.

Where every blob of the sweep scores under the threshold, the search sweeps again at full scale
and takes the most confident blob of radius ``small_radius_px`` or less, if it reaches the
network's ``small_threshold`` (`pipelines.ball.acd.sweep.small_ball`). That threshold is
calibrated as the first one is, on choices made by networks that never saw the image's day:
of each image, the sweep's most confident blob and the pass's, each with whether it lies on the
ball. A pass runs only where the first threshold says "no ball", so it can add a ball or a false
detection, never replace a choice.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from tracklens.app.eval.ballness_data import THRESHOLDS, LabelledFrame, is_hit
from tracklens.pipelines.ball.acd import AcdConfig
from tracklens.pipelines.ball.acd.ballness import BallnessMeta
from tracklens.pipelines.ball.acd.sweep import small_ball

NO_PASS = 2.0  # a threshold no confidence reaches: the pass never chooses


@dataclass(frozen=True)
class Choice:
    """One image under one network: each pass's most confident blob, and whether it is on the
    ball."""

    has_ball: bool
    first: float  # the sweep's best confidence
    first_hit: bool
    small: float  # the full-scale pass's best (0: no small blob)
    small_hit: bool


@dataclass(frozen=True)
class PassCounts:
    """Image-level figures of both passes together."""

    hits: int
    with_ball: int
    false: int  # images without a ball that got a detection
    without_ball: int


def counts(choices: Sequence[Choice], threshold: float, small: float) -> PassCounts:
    """The figures at the sweep's `threshold` and the pass's `small` threshold."""
    hits = false = 0
    for c in choices:
        first = c.first >= threshold
        second = not first and c.small >= small
        if c.has_ball:
            hits += (first and c.first_hit) or (second and c.small_hit)
        else:
            false += first or second
    with_ball = sum(c.has_ball for c in choices)
    return PassCounts(hits, with_ball, false, len(choices) - with_ball)


def calibrated(choices: Sequence[Choice], threshold: float, false_weight: float) -> float:
    """The pass's threshold of the best hit rate - `false_weight` x false rate on `choices` (of
    equal gains the highest; NO_PASS where nothing is gained)."""
    best, best_t = -np.inf, NO_PASS
    for t in (NO_PASS, *reversed(THRESHOLDS)):
        c = counts(choices, threshold, t)
        gain = c.hits / max(1, c.with_ball) - false_weight * c.false / max(1, c.without_ball)
        if gain > best + 1e-12:
            best, best_t = gain, t
    return best_t


def as_written(threshold: float) -> float | None:
    """A calibrated threshold as `ballness.json` holds it: None where the pass gains nothing."""
    return None if threshold >= NO_PASS else threshold


class TorchScorer:
    """A torch network as a `PatchScorer`, so that training scores the pass through the
    pipeline's own code (`small_ball`)."""

    def __init__(self, net, meta: BallnessMeta) -> None:  # net: torch.nn.Module
        self.net = net
        self.meta = meta

    def confidences(self, patches: np.ndarray) -> np.ndarray:
        import torch

        if len(patches) == 0:
            return np.zeros(0)
        with torch.no_grad():
            logits = self.net(torch.from_numpy(np.ascontiguousarray(patches, np.float32)))
        return torch.sigmoid(logits.squeeze(1)).numpy().astype(np.float64)


def choice(
    scorer: TorchScorer,
    confidences: np.ndarray,
    hit: np.ndarray,
    frame: LabelledFrame,
    image: np.ndarray,
) -> Choice:
    """Both passes' choices on one image: the sweep's from its blobs' `confidences` (and
    whether each is a `hit`), the pass's run on `image` under `scorer`."""
    j = int(np.argmax(confidences)) if len(confidences) else -1
    first, first_hit = (float(confidences[j]), bool(hit[j])) if j >= 0 else (0.0, False)
    best = small_ball(image, AcdConfig(), scorer, 0.0).chosen  # whatever its confidence
    if best is None:
        return Choice(bool(frame.balls), first, first_hit, 0.0, False)
    return Choice(bool(frame.balls), first, first_hit, best.confidence, is_hit(best.centre, frame))
