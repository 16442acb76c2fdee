"""Milliseconds per 640x480 frame for each stage of the ball tracker, and for the whole run.

Run: `.venv/bin/python -m bench.bench_ball [--frames 300] [--scenario exp3]`.
The simulator renders the frames first (not timed); then each stage runs on the same frames:
ACD literal and default, ODM (full frame, and in the window around the prediction), a Kalman
step (predict + update), the Rerun logging of a frame's visuals (off the control path, in its
own thread in a real run), and the whole pipeline step as `tracklens run` drives it, with no
logging. One OpenCV thread, as on the robot's control core. Budgets from DESIGN.md.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import rerun as rr
from tracklens.app.sources.conversions import odometry_reading, pinhole_from_sim
from tracklens.blueprints import ball as ball_blueprint
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import BallSimulator, BallTruth
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.tracker import BallTracker, TrackerConfig
from tracklens.pipelines.odometry import OdometryReading


def percentiles(samples_s: list[float]) -> str:
    ms = np.array(samples_s) * 1e3
    return f"median {np.median(ms):6.3f}  p95 {np.percentile(ms, 95):6.3f}  max {ms.max():6.3f}"


def timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def record(scenario: str, frames: int, hue: int) -> tuple[BallSimulator, list]:
    sim = BallSimulator(scenario, ball_hue=hue, seed=1)
    messages = []
    for m in sim.stream():
        if (
            isinstance(m, CameraFrame)
            and sum(isinstance(x, CameraFrame) for x in messages) >= frames
        ):
            break
        messages.append(m)
    return sim, messages


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--scenario", default="exp3")
    parser.add_argument("--hue", type=int, default=0)
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)

    sim, messages = record(args.scenario, args.frames, args.hue)
    camera = pinhole_from_sim(sim.camera)
    config = BallPipelineConfig()
    images = [m.image for m in messages if isinstance(m, CameraFrame)]
    print(f"{len(images)} frames of sim:{args.scenario}, ball hue {args.hue}, 640x480, 1 thread")

    # The whole step, as `tracklens run --no-rerun` drives it (results kept for the stages below).
    pipeline = BallPipeline(config, camera)
    step_s, results, odometry_s = [], [], []
    for m in messages:
        if isinstance(m, Odometry):
            odometry_s.append(timed(lambda m=m: pipeline.on_odometry(odometry_reading(m))))
        elif isinstance(m, CameraFrame):
            t0 = time.perf_counter()
            results.append(pipeline.on_frame(m.stamp_ns, m.image))
            step_s.append(time.perf_counter() - t0)

    literal = AcdConfig(mode="literal")
    acd_literal = [timed(lambda im=im: detect_colour(im, literal)) for im in images]
    acd_default = [
        timed(lambda im=im: detect_colour(im, config.acd, camera, config.ball_radius_m))
        for im in images
    ]
    hue = next(r.hue for r in results if r.hue is not None)
    odm_full = [timed(lambda im=im: detect_ball(im, hue, OdmConfig())) for im in images]
    predicted = [
        (r.odm.detection.u, r.odm.detection.v) if r.odm and r.odm.detection else None
        for r in results
    ]
    odm_roi = [
        timed(lambda im=im, p=p: detect_ball(im, hue, OdmConfig(), predicted_px=p))
        for im, p in zip(images[1:], predicted[:-1], strict=True)
        if p is not None
    ]

    tracker = BallTracker(TrackerConfig())
    tracker.on_odometry(OdometryReading(0, 0.0, 0.0, 0.0))
    R = np.diag([1e-3, 1e-3])
    tracker.start(0, np.array([3.0, 0.5]), R)
    kalman = []
    for k in range(1, 5001):
        reading = OdometryReading(k * 30_000_000, 0.01 * k, 0.0, 0.001 * k, 0.3, 0.0, 0.03)
        z = np.array([3.0 - 0.01 * k, 0.5])
        kalman.append(timed(lambda r=reading, z=z: (tracker.on_odometry(r), tracker.update(z, R))))

    with tempfile.TemporaryDirectory() as tmp:
        rec = rr.RecordingStream("tracklens_bench")
        rec.save(Path(tmp) / "bench.rrd")
        ball_blueprint.log_static(rec, camera)
        truths = [m for m in messages if isinstance(m, BallTruth)]
        logging = []
        for r, im, t in zip(results, images, truths, strict=False):
            rec.set_time("frame", sequence=r.frame)
            view = ball_blueprint.BallTruthView(t.x_m, t.y_m, t.u, t.v, t.radius_px, 1.0)
            logging.append(
                timed(lambda r=r, im=im, v=view: ball_blueprint.log_frame(rec, r, im, v))
            )
        rec.flush()
        rec.disconnect()

    rows = [
        ("ACD literal (paper)", acd_literal, "3 ms"),
        ("ACD default", acd_default, "3 ms"),
        ("ODM, full frame", odm_full, "1 ms"),
        ("ODM, window at the prediction", odm_roi, "1 ms"),
        ("Kalman step (predict + update)", kalman, "0.05 ms"),
        ("odometry message (predict)", odometry_s, ""),
        ("Rerun log_frame (own thread)", logging, "3 ms"),
        ("whole pipeline step, no logging", step_s, "10 ms (sample to command)"),
    ]
    width = max(len(name) for name, _, _ in rows)
    for name, samples, budget in rows:
        print(f"{name:<{width}}  {percentiles(samples)}  ms   budget {budget}")
    acd_frames = sum(r.acd is not None for r in results)
    print(
        f"ACD ran on {acd_frames} of {len(results)} frames; "
        f"mean step {statistics.fmean(step_s) * 1e3:.3f} ms"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
