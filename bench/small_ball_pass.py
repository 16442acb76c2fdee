"""The default mode's small-ball pass across days: what it adds where the sweep says "no ball".

    .venv/bin/python -m bench.small_ball_pass [--data ../shared/data]

Where the half-scale sweep's blobs all score under the threshold, `detect_colour` sweeps again
at full scale and scores the blobs of radius ``small_radius_px`` or less, taking the most
confident at the network's ``small_threshold`` or more (`pipelines.ball.acd.sweep.small_ball`;
`tracklens train` calibrates it on every image's out-of-fold choices, `app.eval.ballness_small`).
This trains the three folds of `tracklens train` (about 16 minutes; it needs torch, as training
does) and, with each fold's network, runs that pass on the RoboCup images of the days it never
saw:

- each fold's own threshold for the pass, calibrated on its calibration days as the first is
  (hit rate - 2 x false rate; of equal gains, the higher threshold);
- the held-out days' hits and false detections without the pass, with it at that threshold,
  and with it at the shipped network's ``small_threshold``.

Not in `make bench`: it trains.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tracklens.app.eval.ballness_data import robocup_frames
from tracklens.app.eval.ballness_small import NO_PASS, Choice, as_written, calibrated, counts
from tracklens.app.eval.ballness_train import (
    FALSE_WEIGHT,
    Fold,
    TrainConfig,
    check_robocup_order,
    collect,
    cross_validate,
    small_choices,
)
from tracklens.pipelines.ball.acd.ballness import default_scorer

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA)
    args = parser.parse_args(argv)
    config = TrainConfig(data=args.data)
    images = collect(config.data, config.cache)
    frames = list(robocup_frames(config.data / "robocup_ml"))
    check_robocup_order(frames, images, config.cache)
    folds: list[tuple[Fold, list[Choice], list[Choice]]] = []

    def on_fold(fold: Fold) -> None:
        calib = small_choices(fold.net, frames, images, fold.calib_groups)
        test = small_choices(fold.net, frames, images, fold.test_groups)
        folds.append((fold, calib, test))

    cross_validate(images, config, frames, on_fold)
    shipped = default_scorer().meta.small_threshold
    shipped_t = NO_PASS if shipped is None else shipped
    total = np.zeros((3, 4), int)
    print(
        "| fold | threshold | pass's threshold (calibration days) | without the pass | with it"
        f" | with it at the shipped {shipped} |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for k, (fold, calib, test) in enumerate(folds, start=1):
        own = calibrated(calib, fold.threshold, FALSE_WEIGHT)
        rows = [counts(test, fold.threshold, t) for t in (NO_PASS, own, shipped_t)]
        total += np.array([[c.hits, c.with_ball, c.false, c.without_ball] for c in rows])
        cells = [f"{c.hits}/{c.with_ball} hits, {c.false}/{c.without_ball} false" for c in rows]
        told = "none, no pass" if as_written(own) is None else f"{own:.2f}"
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
