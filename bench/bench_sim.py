"""Simulator rendering cost: ms per 640x480 camera frame on one core (budget: 10 ms).

Run: .venv/bin/python bench/bench_sim.py
Measures the whole stream (rendering, truth, odometry messages) per camera frame, and the
renderer alone on the same scenes; prints the median and the 95th percentile.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.sim import SCENARIOS, BallSimulator
from tracklens.drivers.sim.lighting import LightDrift
from tracklens.drivers.sim.noise import noise_frames

SECONDS = 6.0


def bench_stream(name: str) -> np.ndarray:
    sim = BallSimulator(name, ball_hue=15, seed=1)
    per_frame = []
    t_prev = time.perf_counter()
    for msg in sim.stream(SECONDS):
        if isinstance(msg, CameraFrame):
            now = time.perf_counter()
            per_frame.append(now - t_prev)
            t_prev = now
    return np.array(per_frame[1:]) * 1e3  # the first frame pays the noise-frame setup


def bench_render(name: str) -> np.ndarray:
    sim = BallSimulator(name, ball_hue=15, seed=1)
    r = sim.renderer()
    noise = noise_frames(np.random.default_rng(0), (480, 640), 3)
    drift = LightDrift.seeded(1.0, np.random.default_rng(0))
    out = []
    for k in range(int(SECONDS * 30)):
        scene = sim._scene(k / 30.0, drift)
        t0 = time.perf_counter()
        r.render(scene, noise[k % 3])
        out.append(time.perf_counter() - t0)
    return np.array(out) * 1e3


def main() -> None:
    cv2.setNumThreads(1)
    t0 = time.perf_counter()
    BallSimulator().renderer()
    print(f"field texture build (once per process): {1e3 * (time.perf_counter() - t0):.0f} ms")
    for name in SCENARIOS:
        s = bench_stream(name)
        r = bench_render(name)
        print(
            f"{name:6s} stream {np.median(s):5.2f} ms/frame (p95 {np.percentile(s, 95):5.2f})"
            f"   render {np.median(r):5.2f} ms/frame (p95 {np.percentile(r, 95):5.2f})"
        )


if __name__ == "__main__":
    main()
