"""The ball tracker on a labelled real video: is a track running where the ball is detected?

Run: `.venv/bin/python -m bench.ball2_track [--hue 30-80]` (defaults: ball2.mp4 of the shared
data, configs/ball2.toml, its labels). Every frame goes through the ball pipeline. Scored
against the labels (frame,u,v,radius_px,visible): a detection is on the ball when its centre is
within one label radius of the label's; on those frames, the share with a track running
(`tracking` or `coasting`, not `searching` or `lost`), the range each measurement used, the
centre and radius errors; on the frames without the ball, the detections and running tracks.
`--hue LO-HI` gives the pipeline the ball's colour (ACD skipped), to judge ranging and tracking
apart from the colour search; `--centre` picks the ODM's centre (the labels' own centre and
radius are the minimum enclosing circle of the ball's colour mask, so they favour "enclosing").
"""

from __future__ import annotations

import argparse
import csv
import math
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
from tracklens.app.config import load_world
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.video import VideoFileSource
from tracklens.pipelines.ball.acd import HueInterval
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.odm import CENTRES, OdmConfig
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.result import TrackState

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "ball_videos"
RUNNING = (TrackState.TRACKING, TrackState.COASTING)


def read_labels(path: Path) -> dict[int, tuple[float, float, float] | None]:
    """frame -> (u, v, radius_px) where the ball is visible, None where it is not."""
    out: dict[int, tuple[float, float, float] | None] = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            seen = row["visible"].strip() == "1"
            out[int(row["frame"])] = (
                (float(row["u"]), float(row["v"]), float(row["radius_px"])) if seen else None
            )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--video", type=Path, default=DATA / "ball2.mp4")
    parser.add_argument("--labels", type=Path, default=DATA / "ball2.labels.csv")
    parser.add_argument("--camera-config", type=Path, default=ROOT / "configs" / "ball2.toml")
    parser.add_argument("--hue", help="the ball's hue interval LO-HI (ACD skipped)")
    parser.add_argument("--centre", choices=CENTRES, default=OdmConfig().centre, help="ODM centre")
    args = parser.parse_args(argv)
    for path in (args.video, args.labels):
        if not path.exists():
            print(f"{path}: not there (the shared data is not in this checkout); nothing to score")
            return 2
    world = load_world(args.camera_config)
    config = BallPipelineConfig(
        ball_radius_m=world.ball_radius_m,
        background=world.background,
        odm=OdmConfig(centre=args.centre),
    )
    if args.hue:
        lo, hi = (int(x) for x in args.hue.split("-"))
        config = replace(config, known_hue=HueInterval(lo, hi))
    pipeline = BallPipeline(config, world.camera)
    labels = read_labels(args.labels)
    on_ball = running = absent = false_det = false_run = 0
    sources: Counter[str] = Counter()
    refusals: Counter[str] = Counter()
    centre_err, radius_err = [], []
    for frame in VideoFileSource(args.video).frames():
        if not isinstance(frame, CameraFrame):
            continue  # a frame that does not decode
        r = pipeline.on_frame(frame.stamp_ns, frame.image)
        det = None if r.odm is None else r.odm.detection
        if r.refusal is not None:
            refusals[str(r.refusal.reason)] += 1
        label = labels.get(r.frame)
        if label is None:
            absent += r.frame in labels
            false_det += det is not None and r.frame in labels
            false_run += r.state in RUNNING and r.frame in labels
            continue
        u, v, radius = label
        if det is None or math.hypot(det.u - u, det.v - v) > radius:
            continue
        on_ball += 1
        running += r.state in RUNNING
        centre_err.append(math.hypot(det.u - u, det.v - v))
        radius_err.append(det.radius_px - radius)
        if r.state is TrackState.TRACKING:
            sources[str(r.range_source)] += 1
    visible = sum(label is not None for label in labels.values())
    print(f"{args.video.name}: {visible} frames with the ball, {absent} without")
    print(f"  detection on the ball: {on_ball} ({100 * on_ball / max(visible, 1):.1f} %)")
    if on_ball:
        print(
            f"  track running on those: {running} ({100 * running / on_ball:.1f} %);"
            f" ranges while tracking: {dict(sources)}"
        )
        print(
            f"  centre error median {np.median(centre_err):.1f} px, p95"
            f" {np.percentile(centre_err, 95):.1f} px; radius error median"
            f" {np.median(radius_err):+.1f} px"
        )
    print(f"  frames without the ball: {false_det} with a detection, {false_run} with a track")
    print(f"  refused track starts (frames): {dict(refusals)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
