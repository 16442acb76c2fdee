"""Milliseconds per frame for the follower (paper 2): region growing at 320x240 and 640x480,
the laser sectors and rules, and the whole two-camera step.

Run: `.venv/bin/python -m bench.bench_follow [--frames 300]`.
Frames are hand-made (textured grey room, a person: shirt, trousers, skin; noise; walking
across the view), rendered before timing. "Region growing" is the whole per-camera vision
stage: BGR -> HSI, the seed pixel near the last centroid, the grown region and its centroid.
One OpenCV thread, as on the robot's control core. Budgets from DESIGN.md.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import cv2
import numpy as np
from tracklens.pipelines.follow.config import CameraGeometry, FollowConfig, PanTiltReading
from tracklens.pipelines.follow.hsi import to_hsi
from tracklens.pipelines.follow.laser import Avoider, LaserConfig, LaserReading, SectorSplitter
from tracklens.pipelines.follow.pipeline import FollowPipeline
from tracklens.pipelines.follow.region_growing import (
    ColourModel,
    GrowConfig,
    find_seed_pixel,
    grow_region,
)

SHIRT_BGR = (150, 60, 170)  # hue about 325, intensity about 127
TROUSERS_BGR = (90, 60, 40)
SKIN_BGR = (120, 150, 200)


def percentiles(samples_s: list[float]) -> str:
    ms = np.array(samples_s) * 1e3
    return f"median {np.median(ms):6.3f}  p95 {np.percentile(ms, 95):6.3f}  max {ms.max():6.3f}"


def timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def frames(width: int, height: int, n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    tiles = rng.integers(90, 170, (height // 16 + 1, width // 16 + 1), dtype=np.uint8)
    room = cv2.resize(tiles, (width // 16 * 16 + 16, height // 16 * 16 + 16), None, 16, 16, 0)
    room = cv2.cvtColor(room[:height, :width], cv2.COLOR_GRAY2BGR)
    out = []
    s = width / 320.0
    for k in range(n):
        img = room.copy()
        cx = int(width * (0.3 + 0.4 * (0.5 + 0.5 * math.sin(k / 20.0))))
        top = int(40 * s)
        cv2.circle(img, (cx, top), int(14 * s), SKIN_BGR, -1)
        cv2.rectangle(
            img,
            (cx - int(28 * s), top + int(16 * s)),
            (cx + int(28 * s), top + int(100 * s)),
            SHIRT_BGR,
            -1,
        )
        cv2.rectangle(
            img,
            (cx - int(24 * s), top + int(100 * s)),
            (cx + int(24 * s), height - 1),
            TROUSERS_BGR,
            -1,
        )
        noise = rng.normal(0.0, 4.0, img.shape)
        out.append(np.clip(img + noise, 0, 255).astype(np.uint8))
    return out


def bench_region_growing(width: int, height: int, n: int) -> None:
    imgs = frames(width, height, n)
    model = ColourModel.from_ranges((310, 340), (115, 145))
    cfg = GrowConfig()
    near = None
    times, pixels = [], []
    for img in imgs:
        t0 = time.perf_counter()
        hsi = to_hsi(img)
        seed_px = find_seed_pixel(hsi, model, cfg.min_saturation, near=near)
        region = None if seed_px is None else grow_region(hsi, seed_px, model, cfg)
        times.append(time.perf_counter() - t0)
        near = None if region is None else region.centroid
        pixels.append(0 if region is None else region.pixels)
    hsi_t = [timed(lambda img=img: to_hsi(img)) for img in imgs]
    budget = 1.0 if width == 320 else 3.0
    print(
        f"region growing {width}x{height} (HSI + seed + grow): {percentiles(times)} ms"
        f"  (budget {budget} ms; HSI alone median {np.median(hsi_t) * 1e3:.3f} ms;"
        f" region {int(np.median(pixels))} px)"
    )


def bench_laser(n: int) -> None:
    rng = np.random.default_rng(1)
    split, avoid = SectorSplitter(LaserConfig()), Avoider(LaserConfig())
    scans = []
    for k in range(n):
        r = rng.uniform(0.2, 6.0, 181)
        r[rng.random(181) < 0.05] = np.nan
        scans.append(LaserReading(k, math.radians(-90), math.radians(1), r, 30.0))
    times = [timed(lambda s=s: avoid.step(split.sectors(s))) for s in scans]
    print(f"laser sectors + rules (181 beams): {percentiles(times)} ms  (budget 0.1 ms)")


def bench_step(n: int) -> None:
    cams = (
        CameraGeometry("left", 320, 240, 277.0, 277.0, 160.0, 120.0, 0.175),
        CameraGeometry("right", 320, 240, 277.0, 277.0, 160.0, 120.0, -0.175),
    )
    p = FollowPipeline(FollowConfig(known_hue_deg=(310, 340), known_intensity=(115, 145)), cams)
    left, right = frames(320, 240, n, seed=2), frames(320, 240, n, seed=3)
    scan = np.full(181, 3.0)
    times = []
    for k in range(n):
        stamp = k * 33_333_333
        for c in cams:
            p.on_pan_tilt(PanTiltReading(stamp, c.camera_id, 0.0, 0.0))
        p.on_laser(LaserReading(stamp, math.radians(-90), math.radians(1), scan, 30.0))
        images = {"left": left[k], "right": right[k]}
        times.append(timed(lambda s=stamp, i=images: p.on_frames(s, i)))
    print(f"whole step, two 320x240 cameras + laser: {percentiles(times)} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    bench_region_growing(320, 240, args.frames)
    bench_region_growing(640, 480, args.frames)
    bench_laser(args.frames)
    bench_step(args.frames)


if __name__ == "__main__":
    main()
