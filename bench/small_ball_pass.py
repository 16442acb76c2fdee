"""The default mode's small-ball pass across days: what it adds where the sweep says "no ball".

    .venv/bin/python -m bench.small_ball_pass [--data ../shared/data]

Where the half-scale sweep's blobs all score under the threshold, `detect_colour` sweeps again
at full scale and scores the blobs of radius ``small_radius_px`` or less, taking the most
confident at ``small_confidence`` or more (`pipelines.ball.acd.sweep.small_ball`). This trains
the three folds of `tracklens train` (about 16 minutes; it needs torch, as training does) and,
with each fold's network, runs that pass on the RoboCup images of the days it never saw:

- each fold's own threshold for the pass, calibrated on its calibration days as `calibrate`
  calibrates the first (hit rate - 2 x false rate; of equal gains, the higher threshold);
- the held-out days' hits and false detections without the pass, with it at that threshold,
  and with it at ``small_confidence``, the figure the shipped setting stands for.

Not in `make bench`: it trains.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tracklens.app.eval.ballness_data import LabelledFrame, is_hit, robocup_frames
from tracklens.app.eval.ballness_train import (
    CONTEXT,
    FALSE_WEIGHT,
    PATCH_SIZE,
    Fold,
    ImageBlobs,
    TrainConfig,
    collect,
    cross_validate,
    predict,
)
from tracklens.pipelines.ball.acd import AcdConfig
from tracklens.pipelines.ball.acd.ballness import BallnessMeta
from tracklens.pipelines.ball.acd.sweep import small_ball

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


@dataclass(frozen=True)
class Choice:
    """One image under one fold's network: each pass's most confident blob, and whether it is
    on the ball."""

    has_ball: bool
    first: float  # the sweep's best confidence
    first_hit: bool
    small: float  # the full-scale pass's best (0: no small blob)
    small_hit: bool


def counts(choices: list[Choice], threshold: float, small: float) -> tuple[int, int, int, int]:
    """(hits, images with a ball, false, images without) at the two thresholds."""
    hits = false = 0
    for c in choices:
        first = c.first >= threshold
        second = not first and c.small >= small
        if c.has_ball:
            hits += (first and c.first_hit) or (second and c.small_hit)
        else:
            false += first or second
    with_ball = sum(c.has_ball for c in choices)
    return hits, with_ball, false, len(choices) - with_ball


def calibrated(choices: list[Choice], threshold: float) -> float:
    """The pass's threshold of the best hit rate - FALSE_WEIGHT x false rate on `choices` (of
    equal gains the highest; 2.0, no pass, where nothing is gained)."""
    best, best_t = -np.inf, 2.0
    for t in (2.0, *np.round(np.linspace(0.99, 0.05, 95), 2)):
        hits, with_ball, false, without = counts(choices, threshold, float(t))
        gain = hits / max(1, with_ball) - FALSE_WEIGHT * false / max(1, without)
        if gain > best + 1e-12:
            best, best_t = gain, float(t)
    return best_t


class FoldScorer:
    """A fold's torch network behind `BallnessScorer`'s interface, so that the pass is scored
    by the pipeline's own code (`small_ball`)."""

    def __init__(self, net) -> None:
        self.net = net
        background = AcdConfig().background
        self.meta = BallnessMeta(PATCH_SIZE, CONTEXT, 0.0, background, 0.0)

    def confidences(self, patches: np.ndarray) -> np.ndarray:
        import torch

        if len(patches) == 0:
            return np.zeros(0)
        with torch.no_grad():
            logits = self.net(torch.from_numpy(np.ascontiguousarray(patches, np.float32)))
        return torch.sigmoid(logits.squeeze(1)).numpy().astype(np.float64)


# the pass with every small blob eligible: its most confident is chosen, whatever its confidence
EVERY_SMALL_BLOB = replace(AcdConfig(), small_confidence=0.0)


def choice(
    scorer: FoldScorer, blobs: ImageBlobs, frame: LabelledFrame, image: np.ndarray
) -> Choice:
    """Both passes' choices on one image under a fold's network."""
    (conf,) = predict(scorer.net, [blobs])
    j = int(np.argmax(conf)) if len(conf) else -1
    first, first_hit = (float(conf[j]), bool(blobs.hit[j])) if j >= 0 else (0.0, False)
    best = small_ball(image, EVERY_SMALL_BLOB, scorer).chosen
    if best is None:
        return Choice(bool(frame.balls), first, first_hit, 0.0, False)
    return Choice(bool(frame.balls), first, first_hit, best.confidence, is_hit(best.centre, frame))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA)
    args = parser.parse_args(argv)
    config = TrainConfig(data=args.data)
    images = collect(config.data, config.cache)
    frames = list(robocup_frames(config.data / "robocup_ml"))
    for (frame, _), blobs in zip(frames, images, strict=False):
        if (frame.name, frame.group) != (blobs.name, blobs.group):
            raise SystemExit(f"{config.cache}: not in robocup_ml's order; remove it")
    folds: list[tuple[Fold, list[Choice], list[Choice]]] = []

    def on_fold(fold: Fold) -> None:
        calib, test = [], []
        scorer = FoldScorer(fold.net)
        for (frame, image), blobs in zip(frames, images, strict=False):
            if frame.group in fold.calib_groups:
                calib.append(choice(scorer, blobs, frame, image))
            elif frame.group in fold.test_groups:
                test.append(choice(scorer, blobs, frame, image))
        folds.append((fold, calib, test))

    cross_validate(images, config, frames, on_fold)
    shipped = AcdConfig().small_confidence
    total = np.zeros((3, 4), int)
    print(
        "| fold | threshold | pass's threshold (calibration days) | without the pass | with it"
        f" | with it at {shipped} |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for k, (fold, calib, test) in enumerate(folds, start=1):
        own = calibrated(calib, fold.threshold)
        rows = [counts(test, fold.threshold, t) for t in (2.0, own, shipped)]
        total += np.array(rows)
        cells = [f"{h}/{w} hits, {f}/{n} false" for h, w, f, n in rows]
        told = "none, no pass" if own > 1.0 else f"{own:.2f}"
        print(
            f"| {k} | {fold.threshold:.2f} | {told} ({len(calib)} RoboCup images) | "
            + " | ".join(cells)
            + " |"
        )
    cells = [f"{h}/{w} hits, {f}/{n} false" for h, w, f, n in total]
    print("| RoboCup | | | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
