"""Cost of the ball detector on real images (``../shared/data``): the full search (the sweep and
the learned scorer) on 608x800 RoboCup images, and the per-frame detection while tracking (the
ODM on the found colour, its blob scored by the network) on ball2.mp4's 640x480 frames.

    python -m bench.real_detect [--images 60]

Prints medians of CPU time (one OpenCV thread, as on a robot's loop), per mode.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.eval.images import find_labelled_images
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour
from tracklens.pipelines.ball.acd.ballness import blob_confidence, default_scorer
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


def _ms(fn) -> float:
    t0 = time.process_time()
    fn()
    return 1e3 * (time.process_time() - t0)


def full_search(n: int) -> dict[str, float]:
    images = find_labelled_images(DATA / "robocup_ml")[:: max(1, 861 // n)][:n]
    frames = [cv2.imread(str(i.image)) for i in images]
    out = {}
    for mode in ("literal", "rules", "default"):
        config = AcdConfig(mode=mode)
        detect_colour(frames[0], config)  # warm-up (the network's first run)
        out[mode] = float(
            np.median([_ms(lambda f=f, c=config: detect_colour(f, c)) for f in frames])
        )
    return out


def tracking(n: int) -> dict[str, float]:
    cap = cv2.VideoCapture(str(DATA / "ball_videos" / "ball2.mp4"))
    frames = []
    while len(frames) < 400:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f)
    cap.release()
    acd = detect_colour(frames[120], AcdConfig(background=("white",)))
    if acd.interval is None:
        raise SystemExit("no colour found on ball2 frame 120")
    scorer = default_scorer()
    odm, conf = [], []
    predicted = None
    for f in frames[100 : 100 + n]:
        t0 = time.process_time()
        r = detect_ball(f, acd.interval, OdmConfig(), background=("white",), predicted_px=predicted)
        t1 = time.process_time()
        if r.detection is not None:
            blob_confidence(scorer, f, r.detection.contour)
            predicted = (r.detection.u, r.detection.v)
        t2 = time.process_time()
        odm.append(1e3 * (t1 - t0))
        conf.append(1e3 * (t2 - t0))
    return {"odm": float(np.median(odm)), "odm + P(ball)": float(np.median(conf))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=60)
    args = parser.parse_args()
    if not DATA.is_dir():
        print(f"no real data at {DATA}: nothing to measure")  # `make bench` goes on
        return 0
    cv2.setNumThreads(1)
    for mode, ms in full_search(args.images).items():
        print(f"full search, 608x800 RoboCup, ACD {mode:<8} {ms:6.1f} ms median")
    for what, ms in tracking(args.images * 4).items():
        print(f"while tracking, 640x480 ball2, {what:<14} {ms:6.2f} ms median")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
