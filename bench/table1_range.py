"""The paper's Table I on the simulator: the range over which each ball colour is tracked.

Run: `.venv/bin/python -m bench.table1_range [--lights 1.0,0.5] [--colours red,blue]`.
The `range` scenario rolls the ball straight away from 0.5 m to 9 m in front of a still robot.
A frame counts as tracked when the tracker is in `tracking` and its position is within 10 % of
the distance (at least 0.1 m) of the truth; the table gives the first and last distance of the
longest stretch of tracked frames (gaps of up to 5 frames bridged), and the share of all frames
tracked, and the tracked distance's relative error (median and 95th percentile over the frames
with a track). The paper: red 2.0 to 6.2 m, yellow 2.0 to 4.1 m; the aim here is 0.5 to 8 m for
every hue.
"""

from __future__ import annotations

import argparse

import numpy as np
from tracklens.app.sources.conversions import odometry_reading, pinhole_from_sim
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import BallSimulator, BallTruth
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.result import TrackState

COLOURS = {
    "red": 0,
    "orange": 12,
    "yellow": 25,
    "cyan": 92,
    "blue": 110,
    "violet": 135,
    "magenta": 155,
    "pink": 170,
}
MAX_GAP = 5


def tracked_frames(
    hue: int, light: float, saturation: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per frame: the true distance, whether the ball was tracked there, and the tracked
    distance's relative error (NaN without a track)."""
    sim = BallSimulator("range", ball_hue=hue, ball_saturation=saturation, light=light, seed=seed)
    pipeline = BallPipeline(BallPipelineConfig(), pinhole_from_sim(sim.camera))
    distance, ok, range_error, last = [], [], [], None
    for m in sim.stream():
        if isinstance(m, Odometry):
            pipeline.on_odometry(odometry_reading(m))
        elif isinstance(m, CameraFrame):
            last = pipeline.on_frame(m.stamp_ns, m.image)
        elif isinstance(m, BallTruth):
            d = m.distance_m
            good = last.state is TrackState.TRACKING and last.track is not None
            rel = np.nan
            if good:
                error = float(np.hypot(last.track.x[0] - m.x_m, last.track.x[1] - m.y_m))
                good = error <= max(0.1, 0.1 * d)
                rel = abs(float(np.hypot(*last.track.x[:2])) / d - 1.0)
            distance.append(d)
            ok.append(good)
            range_error.append(rel)
    return np.array(distance), np.array(ok), np.array(range_error)


def longest_stretch(ok: np.ndarray) -> tuple[int, int] | None:
    """First and last index of the longest run of True, bridging gaps of up to MAX_GAP."""
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return None
    breaks = np.flatnonzero(np.diff(idx) > MAX_GAP + 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    best = int(np.argmax(ends - starts))
    return int(starts[best]), int(ends[best])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lights", default="1.0,0.5", help="light levels, comma separated")
    parser.add_argument("--saturations", default="230", help="ball saturations, comma separated")
    parser.add_argument("--colours", default=",".join(COLOURS), help="colours, comma separated")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    lights = [float(x) for x in args.lights.split(",")]
    saturations = [int(x) for x in args.saturations.split(",")]
    print(
        "| colour | hue | saturation | light | start (m) | end (m) | frames tracked "
        "| range error median / p95 (%) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in args.colours.split(","):
        if name not in COLOURS:
            parser.error(f"unknown colour {name!r} (known: {', '.join(COLOURS)})")
        hue = COLOURS[name]
        for saturation in saturations:
            for light in lights:
                distance, ok, range_error = tracked_frames(hue, light, saturation, args.seed)
                tracked = range_error[np.isfinite(range_error)]
                errors = (
                    "- / -"
                    if tracked.size == 0
                    else " / ".join(f"{100 * np.percentile(tracked, q):.1f}" for q in (50, 95))
                )
                stretch = longest_stretch(ok)
                cells = (
                    "- | -"
                    if stretch is None
                    else (f"{distance[stretch[0]]:.1f} | {distance[stretch[1]]:.1f}")
                )
                print(
                    f"| {name} | {hue} | {saturation} | {light} | {cells} "
                    f"| {100 * ok.mean():.0f} % | {errors} |"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
