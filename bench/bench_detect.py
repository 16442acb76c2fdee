"""Milliseconds per frame of the ball detectors: literal ACD, default ACD, ODM (full frame and
with a prediction window), on simulator stills (640x480), on frames all of the ball's hue, and on
the real RoboCup images.

    .venv/bin/python bench/bench_detect.py [--repeat N]

One thread (cv2.setNumThreads(1)); each figure is the median over frames of the best of N runs
of that frame, so a busy machine inflates it less. Not a test: budgets (DESIGN.md) are ACD <= 3 ms,
ODM <= 1 ms a 640x480 frame on one core.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tracklens.pipelines.ball.acd import AcdConfig, HueInterval, detect_colour
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
SIM_CAMERA = PinholeCamera(640, 480, 320.0, 320.0, 320.0, 240.0, 0.80, 40.0)


def best_ms(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def sim_frames():
    from tracklens.drivers.sim import render_still

    frames = []
    for i, (d, hue) in enumerate(((1.0, 0), (3.0, 20), (6.0, 110), (2.0, 150), (4.0, 170))):
        f = render_still(d, 10.0 * (i - 2), ball_hue=hue, seed=i)
        frames.append((f.image, (f.truth.u, f.truth.v), hue))
    return frames


def robocup_frames():
    folder = DATA / "robocup_ml" / "20230709" / "r5"
    return [cv2.imread(str(p)) for p in sorted(folder.glob("*.jpg"))] if folder.is_dir() else []


def walls_of_the_balls_hue():
    """640x480 frames all of one hue (a wall of the ball's colour filling the view): flat,
    shaded left to right, and with V noise. (name, image, hue interval)."""
    rng = np.random.default_rng(0)
    frames = []
    for name, value in (
        ("flat", np.full((480, 640), 200, np.uint8)),
        ("shaded", np.tile(np.linspace(30, 220, 640).astype(np.uint8), (480, 1))),
        ("V noise", rng.integers(30, 220, (480, 640), dtype=np.uint8)),
    ):
        hsv = np.dstack([np.full_like(value, 17), np.full_like(value, 200), value])
        frames.append((name, cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR), HueInterval(10, 25)))
    return frames


def report_walls(repeat: int) -> None:
    """ODM on a frame all of the ball's hue, with no track and while tracking a ball of 20 px
    at the centre (the window's blob is cut by its edge, so the whole frame is looked at)."""
    print("\na frame all of the ball's hue, ODM default (640x480)")
    for name, image, iv in walls_of_the_balls_hue():
        searching = best_ms(lambda im=image, iv=iv: detect_ball(im, iv, OdmConfig()), repeat)
        tracking = best_ms(
            lambda im=image, iv=iv: detect_ball(
                im, iv, OdmConfig(), predicted_px=(320.0, 240.0), predicted_radius_px=20.0
            ),
            repeat,
        )
        print(f"  {name:10s} no prediction {searching:6.2f} ms   tracking {tracking:6.2f} ms")


def report(name: str, images, repeat: int, camera=None, predicted=None, intervals=None) -> None:
    rows = []
    for label, cfg in (("ACD literal", AcdConfig(mode="literal")), ("ACD default", AcdConfig())):
        times = [
            best_ms(lambda im=im, c=cfg: detect_colour(im, c, camera, 0.11), repeat)
            for im in images
        ]
        rows.append((label, times))
    if intervals is not None:
        for label, cfg, pred in (
            ("ODM literal, full frame", OdmConfig(mode="literal"), None),
            ("ODM default, full frame", OdmConfig(), None),
            ("ODM default, predicted window", OdmConfig(), predicted),
        ):
            times = []
            for k, im in enumerate(images):
                p = None if pred is None else pred[k]
                iv = intervals[k]
                times.append(
                    best_ms(
                        lambda im=im, iv=iv, c=cfg, p=p: detect_ball(im, iv, c, predicted_px=p),
                        repeat,
                    )
                )
            rows.append((label, times))
    h, w = images[0].shape[:2]
    print(f"\n{name}: {len(images)} frames {w}x{h}")
    for label, times in rows:
        print(f"  {label:32s} median {statistics.median(times):6.2f} ms   max {max(times):6.2f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    try:
        sim = sim_frames()
    except ImportError as e:
        print(f"simulator unavailable: {e}")
        sim = []
    if sim:
        images = [im for im, _, _ in sim]
        preds = [uv for _, uv, _ in sim]
        ivs = [HueInterval((h - 5) % 180, (h + 5) % 180) for _, _, h in sim]
        report("simulator stills", images, args.repeat, None, preds, ivs)
        report("simulator stills, with the camera prior", images, args.repeat, SIM_CAMERA)
    report_walls(args.repeat)
    real = robocup_frames()
    if real:
        report("RoboCup r5 (real, 608x800)", real, max(1, args.repeat // 3))
    else:
        print(f"\nno real data at {DATA}")


if __name__ == "__main__":
    main()
