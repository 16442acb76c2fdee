"""`tracklens bench`: ms per frame of each stage of the ball tracker and of its whole step, with
logging off and on, at 640x480 and 320x240, against baselines timed in the same run on the same
frames (the paper-literal ACD, a Hough circle detector, CamShift on a hue histogram), and each
detector's hit rate against the simulator's truth on those frames.

The frames are rendered first (not timed). One OpenCV thread, as on the robot's control core.
A hit is a detection whose centre lies within the ball's true image radius (at least 2 px) of
its true centre, on a frame where at least half the ball is visible; every other detection is
false. "Logging on" runs the Rerun log_frame of each frame inline after the step (into a
recording saved to a temporary file): in a real run it is on the sink's own thread. Times are
the process's CPU time, not wall time.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import TypeVar

import cv2
import numpy as np
import rerun as rr
from tracklens.app.sources.conversions import odometry_reading, pinhole_from_sim
from tracklens.blueprints import ball as ball_blueprint
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import BallSimulator, BallTruth
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.tracker import BallTracker, TrackerConfig
from tracklens.pipelines.baselines.camshift import CamShiftConfig, CamShiftTracker
from tracklens.pipelines.baselines.hough import HoughConfig, detect_circle
from tracklens.pipelines.odometry import OdometryReading

Point = tuple[float, float] | None
# The process's CPU time: the machine is shared, and wall time would count other processes' load.
# It includes the Rerun SDK's own threads while logging is on.
cpu_clock = time.process_time


@dataclass(frozen=True)
class Recorded:
    messages: list  # Odometry and CameraFrame, in order
    truths: list[BallTruth]  # one per frame


def record(scenario: str, frames: int, hue: int, seed: int = 1) -> Recorded:
    sim = BallSimulator(scenario, ball_hue=hue, seed=seed)
    messages, truths = [], []
    for m in sim.stream():
        if isinstance(m, BallTruth):
            truths.append(m)
            if len(truths) >= frames:
                break
        else:
            messages.append(m)
    return Recorded(messages, truths)


def scaled(rec: Recorded, camera: PinholeCamera, factor: float) -> tuple[Recorded, PinholeCamera]:
    """The frames, truth pixels and intrinsics scaled by `factor` (area averaging)."""
    if factor == 1.0:
        return rec, camera
    size = (round(camera.width * factor), round(camera.height * factor))
    messages = [
        replace(m, image=cv2.resize(m.image, size, interpolation=cv2.INTER_AREA))
        if isinstance(m, CameraFrame)
        else m
        for m in rec.messages
    ]
    truths = [
        replace(
            t,
            u=(t.u + 0.5) * factor - 0.5,
            v=(t.v + 0.5) * factor - 0.5,
            radius_px=t.radius_px * factor,
        )
        for t in rec.truths
    ]
    cam = replace(
        camera,
        width=size[0],
        height=size[1],
        fx=camera.fx * factor,
        fy=camera.fy * factor,
        cx=(camera.cx + 0.5) * factor - 0.5,
        cy=(camera.cy + 0.5) * factor - 0.5,
    )
    return Recorded(messages, truths), cam


T = TypeVar("T")


def timed(fn: Callable[[], T]) -> tuple[float, T]:
    t0 = cpu_clock()
    out = fn()
    return cpu_clock() - t0, out


def hit_rate(points: list[Point], truths: list[BallTruth]) -> tuple[float, float]:
    """(hits / frames with the ball at least half visible, false detections per frame)."""
    hits = false = visible = 0
    for p, t in zip(points, truths, strict=True):
        seen = t.visible_fraction >= 0.5
        visible += seen
        if p is None:
            continue
        near = seen and math.hypot(p[0] - t.u, p[1] - t.v) <= max(t.radius_px, 2.0)
        hits += near
        false += not near
    return (hits / visible if visible else math.nan), false / max(len(truths), 1)


def _steps(rec: Recorded, camera: PinholeCamera, log: rr.RecordingStream | None):
    """The whole pipeline step over the frames, with its Rerun logging inline when `log`."""
    pipeline = BallPipeline(BallPipelineConfig(), camera)
    times, results = [], []
    truths = iter(rec.truths)
    for m in rec.messages:
        if isinstance(m, Odometry):
            pipeline.on_odometry(odometry_reading(m))
            continue
        t = next(truths)
        t0 = cpu_clock()
        r = pipeline.on_frame(m.stamp_ns, m.image)
        if log is not None:
            log.set_time("frame", sequence=r.frame)
            view = ball_blueprint.BallTruthView(t.x_m, t.y_m, t.u, t.v, t.radius_px, 1.0)
            ball_blueprint.log_frame(log, r, m.image, view)
        times.append(cpu_clock() - t0)
        results.append(r)
    return times, results


def kalman_steps(n: int = 3000) -> list[float]:
    """Predict (by odometry) + update of the tracker alone, on a synthetic drive."""
    tracker = BallTracker(TrackerConfig())
    tracker.on_odometry(OdometryReading(0, 0.0, 0.0, 0.0))
    R = np.diag([1e-3, 1e-3])
    tracker.start(0, np.array([3.0, 0.5]), R)

    def step(reading: OdometryReading, z: np.ndarray) -> None:
        tracker.on_odometry(reading)
        tracker.update(z, R)

    out = []
    for k in range(1, n + 1):
        reading = OdometryReading(k * 30_000_000, 0.01 * k, 0.0, 0.001 * k, 0.3, 0.0, 0.03)
        z = np.array([3.0 - 0.01 * k, 0.5])
        out.append(timed(partial(step, reading, z))[0])
    return out


def bench_resolution(rec: Recorded, camera: PinholeCamera, kalman: list[float]) -> dict:
    """Every row's per-frame times (s) and each detector's accuracy at this resolution."""
    images = [m.image for m in rec.messages if isinstance(m, CameraFrame)]
    step_off, results = _steps(rec, camera, None)
    with tempfile.TemporaryDirectory() as tmp:
        log = rr.RecordingStream("tracklens_bench")
        log.save(Path(tmp) / "bench.rrd")
        ball_blueprint.log_static(log, camera)
        step_on, _ = _steps(rec, camera, log)
        log.flush()
        log.disconnect()
    radius = BallPipelineConfig().ball_radius_m
    literal, default = AcdConfig(mode="literal"), AcdConfig()
    acd_lit = [timed(partial(detect_colour, im, literal)) for im in images]
    acd_def = [timed(partial(detect_colour, im, default, camera, radius)) for im in images]
    hue = next(r.hue for r in results if r.hue is not None)
    odm_full = [timed(partial(detect_ball, im, hue, OdmConfig())) for im in images]
    predicted = [None] + [
        (r.odm.detection.u, r.odm.detection.v) if r.odm and r.odm.detection else None
        for r in results[:-1]
    ]
    odm_roi = [
        timed(partial(detect_ball, im, hue, OdmConfig(), predicted_px=p))[0]
        for im, p in zip(images, predicted, strict=True)
        if p is not None
    ]
    hough_cfg = HoughConfig(
        min_radius_px=max(2, round(3 * camera.width / 640)),
        max_radius_px=round(80 * camera.width / 640),
        accumulator=30.0 * camera.width / 640,
    )
    hough = [timed(partial(detect_circle, im, hough_cfg)) for im in images]
    t = rec.truths[0]
    r0 = max(2, round(t.radius_px * 0.7))  # the inscribed square: ball pixels only
    window = (max(0, round(t.u) - r0), max(0, round(t.v) - r0), 2 * r0, 2 * r0)
    camshift = CamShiftTracker(images[0], window, CamShiftConfig())
    shift = [timed(partial(camshift.step, im)) for im in images]

    def chosen(res) -> Point:
        return None if res.chosen is None else res.chosen.centre

    def uv(d) -> Point:
        return None if d is None else (d.u, d.v)

    pipeline_points = [uv(r.odm.detection) if r.odm else None for r in results]
    return {
        "times": {
            "ACD literal (paper)": [s for s, _ in acd_lit],
            "ACD default": [s for s, _ in acd_def],
            "ODM, full frame": [s for s, _ in odm_full],
            "ODM, window at the prediction": odm_roi,
            "Kalman step (predict + update)": kalman,
            "whole step, logging off": step_off,
            "whole step, logging on (inline)": step_on,
            "baseline: HoughCircles": [s for s, _ in hough],
            "baseline: CamShift (hue histogram)": [s for s, _ in shift],
        },
        "accuracy": {
            "pipeline (ACD default + ODM + KF)": hit_rate(pipeline_points, rec.truths),
            "ACD literal alone, every frame": hit_rate([chosen(r) for _, r in acd_lit], rec.truths),
            "ACD default alone, every frame": hit_rate([chosen(r) for _, r in acd_def], rec.truths),
            "baseline: HoughCircles": hit_rate([uv(c) for _, c in hough], rec.truths),
            "baseline: CamShift (hue histogram)": hit_rate([uv(c) for _, c in shift], rec.truths),
        },
    }


RESOLUTIONS = {"640x480": 1.0, "320x240": 0.5}


def run_bench(frames: int = 300, scenario: str = "exp3", hue: int = 0) -> dict:
    if frames <= 0:
        raise ValueError(f"--frames must be positive, got {frames}")
    cv2.setNumThreads(1)
    rec = record(scenario, frames, hue)
    camera = pinhole_from_sim(BallSimulator(scenario).camera)
    kalman = kalman_steps()
    resolutions: dict[str, dict] = {}
    out = {"scenario": scenario, "hue": hue, "frames": len(rec.truths), "resolutions": resolutions}
    for name, factor in RESOLUTIONS.items():
        rec_s, cam_s = scaled(rec, camera, factor)
        resolutions[name] = bench_resolution(rec_s, cam_s, kalman)
    return out


def format_bench(result: dict) -> str:
    res = result["resolutions"]
    names = list(res)
    rows = list(res[names[0]]["times"])
    width = max(len(r) for r in rows)
    lines = [
        f"{result['frames']} frames of sim:{result['scenario']}, ball hue {result['hue']}, "
        "1 OpenCV thread; ms per frame, median / p95",
        f"{'':<{width}}  " + "  ".join(f"{n:>15}" for n in names),
    ]
    for row in rows:
        cells = []
        for n in names:
            ms = 1e3 * np.asarray(res[n]["times"][row])
            cells.append(f"{np.median(ms):6.3f} / {np.percentile(ms, 95):6.3f}")
        lines.append(f"{row:<{width}}  " + "  ".join(f"{c:>15}" for c in cells))
    lines += ["", "hit rate against the truth (frames with the ball >= half visible), false/frame"]
    for row in res[names[0]]["accuracy"]:
        cells = []
        for n in names:
            rate, false = res[n]["accuracy"][row]
            cells.append(f"{rate:6.1%} {false:5.2f}")
        lines.append(f"{row:<{width}}  " + "  ".join(f"{c:>15}" for c in cells))
    return "\n".join(lines)
