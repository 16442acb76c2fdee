"""CV against IMM on the same simulated runs: innovation, position error, NIS, time per step.

Run: `.venv/bin/python -m bench.imm_vs_cv [--seeds 3] [--scenarios kicks exp1 exp3]`.

Each run (scenario, seed) is rendered once and its messages fed to two ball pipelines that differ
only in `[ball.tracker] model` ("cv", the paper's filter, and "imm"), so both see the same
frames. Per scenario, over all its seeds' frames:

- innovation |y| = |z - H x-bar| (cm; mean and variance, as the paper's experiment 3 gives them:
  about 3 cm and 7 cm^2), over every frame with a measurement (gated ones included);
- position error |track - truth| (cm; mean and p95) over every frame with a track, and the same
  within 0.5 s after a manoeuvre (a truth velocity change over 0.2 m/s in one frame);
- NIS mean (chi-square(2): 2 for a consistent filter), gated measurements and track restarts;
- tracker ms per step: the filter alone replaying the run's measurements (a camera frame's
  prediction and update), timed over the same inputs for both.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from dataclasses import dataclass, field
from itertools import pairwise

import cv2
import numpy as np
from tracklens.app.sources.conversions import odometry_reading, pinhole_from_sim
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import BallSimulator, BallTruth
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline, make_tracker
from tracklens.pipelines.ball.result import BallFrameResult
from tracklens.pipelines.ball.tracker import TrackerConfig

MODELS = ("cv", "imm")
MANOEUVRE_DV = 0.2  # m/s of truth velocity change in one frame: a kick or a stop
AFTER_MANOEUVRE_S = 0.5


@dataclass
class Figures:
    """One model's samples over a scenario's runs."""

    innovation_m: list[float] = field(default_factory=list)
    nis: list[float] = field(default_factory=list)
    error_m: list[float] = field(default_factory=list)
    error_after_manoeuvre_m: list[float] = field(default_factory=list)
    rejected: int = 0
    restarts: int = 0
    step_s: list[float] = field(default_factory=list)


def manoeuvre_frames(truths: list[BallTruth]) -> list[int]:
    """Frames whose truth velocity jumped from the frame before: a kick or a stop."""
    return [
        b.frame for a, b in pairwise(truths) if np.hypot(b.vx - a.vx, b.vy - a.vy) > MANOEUVRE_DV
    ]


def run_both(
    scenario: str, seed: int, hue: int
) -> tuple[dict[str, list[BallFrameResult]], list[BallTruth], list[Odometry]]:
    """One rendered run through a pipeline per model."""
    sim = BallSimulator(scenario, ball_hue=hue, seed=seed)
    camera = pinhole_from_sim(sim.camera)
    base = BallPipelineConfig()
    pipelines = {
        model: BallPipeline(
            dataclasses.replace(base, tracker=dataclasses.replace(base.tracker, model=model)),
            camera,
        )
        for model in MODELS
    }
    results: dict[str, list[BallFrameResult]] = {model: [] for model in MODELS}
    truths, odometry = [], []
    for m in sim.stream():
        if isinstance(m, Odometry):
            odometry.append(m)
            for p in pipelines.values():
                p.on_odometry(odometry_reading(m))
        elif isinstance(m, CameraFrame):
            for model, p in pipelines.items():
                results[model].append(p.on_frame(m.stamp_ns, m.image))
        elif isinstance(m, BallTruth):
            truths.append(m)
    return results, truths, odometry


def time_steps(
    config: TrackerConfig, results: list[BallFrameResult], odometry: list[Odometry]
) -> list[float]:
    """The filter alone on the run's measurements: seconds per camera-frame step."""
    tracker = make_tracker(config)
    events = sorted(
        [(o.stamp_ns, 0, o) for o in odometry] + [(r.stamp_ns, 1, r) for r in results],
        key=lambda e: (e[0], e[1]),
    )
    steps = []
    for _, kind, item in events:
        if kind == 0:
            tracker.on_odometry(odometry_reading(item))
        elif item.measurement is not None:
            if not tracker.active:
                tracker.start(item.stamp_ns, item.measurement, item.measurement_cov)
                continue
            t0 = time.perf_counter()
            tracker.predict_to(item.stamp_ns)
            tracker.update(item.measurement, item.measurement_cov)
            steps.append(time.perf_counter() - t0)
    return steps


def collect(
    figures: Figures,
    results: list[BallFrameResult],
    truths: list[BallTruth],
    manoeuvres: list[int],
) -> None:
    after = {
        k
        for f in manoeuvres
        for k in range(f, f + round(AFTER_MANOEUVRE_S * 30))  # 30 fps
    }
    for r, t in zip(results, truths, strict=True):
        if r.innovation is not None:
            figures.innovation_m.append(float(np.hypot(*r.innovation.y)))
            figures.nis.append(r.innovation.nis)
        figures.rejected += sum(e.startswith("measurement rejected") for e in r.events)
        figures.restarts += sum(e.startswith("track restarted") for e in r.events)
        if r.track is not None:
            error = float(np.hypot(r.track.x[0] - t.x_m, r.track.x[1] - t.y_m))
            figures.error_m.append(error)
            if r.frame in after:
                figures.error_after_manoeuvre_m.append(error)


def row(scenario: str, model: str, f: Figures) -> str:
    inn = np.array(f.innovation_m) * 100
    err = np.array(f.error_m) * 100
    after = np.array(f.error_after_manoeuvre_m) * 100
    after_text = (
        f"{after.mean():6.2f} {np.percentile(after, 95):6.2f}" if after.size else "     -      -"
    )
    return (
        f"{scenario:<6} {model:<4} {inn.mean():6.2f} {inn.var():8.2f}  {err.mean():6.2f} "
        f"{np.percentile(err, 95):6.2f}  {after_text}  {np.mean(f.nis):6.2f} {f.rejected:5d} "
        f"{f.restarts:4d}  {np.median(f.step_s) * 1e3:6.3f}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="runs per scenario (seeds 0..N-1)")
    parser.add_argument("--scenarios", nargs="+", default=["kicks", "exp1", "exp3"])
    parser.add_argument("--hue", type=int, default=0, help="ball hue (0: the paper's red ball)")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    base = BallPipelineConfig().tracker
    print(f"{args.seeds} seeds per scenario, ball hue {args.hue}; cm, cm^2, ms")
    print(
        "scen.  model inn.mean inn.var  err.mean err.p95  after-manoeuvre  NIS    gated "
        "rest.  ms/step"
    )
    print(f"{'':<12}{'':>29}mean    p95")
    for scenario in args.scenarios:
        figures = {model: Figures() for model in MODELS}
        for seed in range(args.seeds):
            results, truths, odometry = run_both(scenario, seed, args.hue)
            manoeuvres = manoeuvre_frames(truths)
            for model in MODELS:
                collect(figures[model], results[model], truths, manoeuvres)
                config = dataclasses.replace(base, model=model)
                figures[model].step_s += time_steps(config, results[model], odometry)
        for model in MODELS:
            print(row(scenario, model, figures[model]))
    print("paper, experiment 3 (CV, real robot): innovation mean ~3 cm, variance ~7 cm^2")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
