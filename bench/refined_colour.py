"""The search's colour on real images: does the refined interval hold the ball's own hue?

Run: `.venv/bin/python -m bench.refined_colour [--videos ball2.mp4,...] [--stride 5]
[--config TOML]` (default: the RoboCup images of the shared data and ball2.mp4, the shipped
network). Every image (every `stride`-th labelled frame of a video) goes through the default
mode's search, as a first start does. Where the search's choice is on a ball (in its box; within
one label radius on a video), the ball's hue is the circular median of its saturated pixels
that are not of the background colours, within 0.8 of its labelled radius; the refined interval
is scored by whether it holds that hue and by how far its centre lies from it. Printed per
source: the choices on a ball, those whose interval holds the ball's hue, and the median and
90th percentile of that distance. An interval that misses the ball's hue tracks a fragment
(ball2: a mp4v copy's 24-43 against a ball of hue 45-48).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.config import WorldConfig, load_pipeline_config, load_world
from tracklens.app.eval.ballness_data import (
    LabelledFrame,
    is_hit,
    robocup_frames,
    video_frames,
)
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour, hue_distance
from tracklens.pipelines.ball.acd.ballness import BallnessScorer, scorer_for
from tracklens.pipelines.ball.acd.hues import circular_median_hue
from tracklens.pipelines.ball.background import background_mask

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
CORE = 0.8  # of the labelled radius: the ball's own pixels, not its outline


def ball_hue(image: np.ndarray, frame: LabelledFrame, config: AcdConfig) -> float | None:
    """The circular median hue of the first labelled ball's saturated, non-background pixels."""
    ball = frame.balls[0]
    hsv = cv2.cvtColor(cv2.GaussianBlur(image, (5, 5), 0), cv2.COLOR_BGR2HSV)
    yy, xx = np.mgrid[: image.shape[0], : image.shape[1]]
    inside = np.hypot(xx + 0.5 - ball.u, yy + 0.5 - ball.v) <= CORE * ball.r
    known = background_mask(hsv, config.background) > 0
    keep = inside & ~known & (hsv[..., 1] >= config.s_min) & (hsv[..., 2] >= config.v_min)
    hues = hsv[..., 0][keep].astype(np.float64)
    if hues.size < 5:
        return None
    return circular_median_hue(hues)


def score(
    frames: Iterator[tuple[LabelledFrame, np.ndarray]],
    config: AcdConfig,
    scorer: BallnessScorer,
    name: str,
) -> None:
    """One line: of the choices on a ball, how many intervals hold its hue, and how far off."""
    on_ball, holds, off = 0, 0, []
    for frame, image in frames:
        if not frame.balls:
            continue
        result = detect_colour(image, config, scorer=scorer)
        chosen, refined = result.chosen, result.refined
        if chosen is None or refined is None or not is_hit(chosen.centre, frame):
            continue
        hue = ball_hue(image, frame, config)
        if hue is None:
            continue
        on_ball += 1
        holds += refined.contains(round(hue))
        off.append(hue_distance(refined.centre, hue))
    if not on_ball:
        print(f"{name}: no choice on a ball")
        return
    print(
        f"{name}: {on_ball} choices on a ball, interval holds its hue on {holds}"
        f" ({100 * holds / on_ball:.1f} %); centre off by median {np.median(off):.1f},"
        f" 90th percentile {np.quantile(off, 0.9):.1f} hues"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--videos", default="ball2.mp4", help="comma-separated, ball_videos/")
    parser.add_argument("--stride", type=int, default=5)
    parser.add_argument("--config", type=Path, help="pipeline TOML (as for run): its [ball.acd]")
    parser.add_argument("--no-robocup", action="store_true")
    args = parser.parse_args()
    if not DATA.is_dir():
        sys.exit(f"{DATA}: no shared data here")
    robocup = acd_config(args.config, load_world(ROOT / "app" / "default_camera.toml"))
    scorer = scorer_for(robocup.model)
    if not args.no_robocup:
        score(robocup_frames(DATA / "robocup_ml"), robocup, scorer, "robocup_ml")
    video = acd_config(args.config, load_world(ROOT / "configs" / "ball2.toml"))
    for name in filter(None, args.videos.split(",")):
        path = Path(name) if "/" in name else DATA / "ball_videos" / name
        labels = path.with_name(path.name.split(".")[0] + ".labels.csv")
        score(video_frames(path, labels, args.stride), video, scorer, str(path))


def acd_config(path: Path | None, world: WorldConfig) -> AcdConfig:
    """The search's settings as a run with that pipeline TOML and camera has them."""
    config = load_pipeline_config(path, world)
    return replace(config.acd, background=config.background)


if __name__ == "__main__":
    main()
