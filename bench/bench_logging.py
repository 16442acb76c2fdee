"""How long the logging thread takes to log one ball frame's visuals, and how many bytes it costs.

Run: `.venv/bin/python -m bench.bench_logging [--frames 300] [--quality 80]`.
Prints ms per frame for `blueprints.ball.log_frame` (JPEG encode included: it runs in the
logging thread, off the control path; budget 3 ms), wall and thread-CPU time, with a breakdown, the
JPEG bytes per frame, and the `.rrd` bytes per frame (file size over frames, everything included:
mask, overlays, plots). rerun's own batching and file threads run beside it: on a 2-core box other
load shows up in the wall time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import rerun as rr
from tracklens.blueprints import ball
from tracklens.pipelines.ball.acd import AcdResult, Candidate, HueInterval
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.odm import Detection, OdmResult
from tracklens.pipelines.ball.result import BallFrameResult, Innovation, TrackEstimate, TrackState

W, H = 640, 480


def field_frame(rng: np.random.Generator, k: int) -> tuple[np.ndarray, tuple[int, int], int]:
    """A field-like 640x480 BGR frame: textured green, white lines, a robot, an orange ball."""
    img = np.empty((H, W, 3), np.uint8)
    img[:] = (40, 130, 45)
    noise = rng.normal(0.0, 7.0, (H // 4, W // 4, 3))
    img[:] = np.clip(img + cv2.resize(noise, (W, H)), 0, 255).astype(np.uint8)
    cv2.line(img, (0, 330), (W, 280), (235, 235, 235), 6)
    cv2.line(img, (420, H), (330, 200), (235, 235, 235), 5)
    cv2.rectangle(img, (60, 150), (150, 260), (20, 20, 20), -1)
    centre = (260 + (k % 60), 300)
    radius = 28
    cv2.circle(img, centre, radius, (0, 110, 255), -1)
    cv2.circle(img, (centre[0] - 8, centre[1] - 9), 8, (80, 190, 255), -1)
    return img, centre, radius


def frame_result(
    rng: np.random.Generator, k: int, centre: tuple[int, int], radius: int
) -> BallFrameResult:
    intervals = tuple(HueInterval(10 * i, 10 * i + 9) for i in range(18))
    cands = []
    for j in range(12):  # a busy sweep: a dozen surviving candidates
        c = (float(centre[0] + 40 * (j % 4) - 60), float(centre[1] + 30 * (j // 4) - 30))
        r = float(radius * (0.5 + 0.1 * j))
        contour = cv2.ellipse2Poly((int(c[0]), int(c[1])), (int(r), int(r * 0.8)), 0, 0, 360, 8)
        cands.append(
            Candidate(intervals[j], contour.astype(np.int32), c, r, 2.5 * r * r, 0.05 * j, 0.05 * j)
        )
    scores = np.full(len(intervals), np.inf)
    scores[:12] = [c.score for c in cands]
    fg = np.zeros((H, W), np.uint8)
    fg[200:H, 100:500] = rng.random((H - 200, 400)) < 0.05
    cv2.circle(fg, centre, radius, 1, -1)
    acd = AcdResult("default", intervals, scores, tuple(cands), cands[0], fg)
    mask = np.zeros((H, W), np.uint8)
    cv2.circle(mask, centre, radius, 1, -1)
    blob = cv2.ellipse2Poly(centre, (radius, radius), 0, 0, 360, 6).astype(np.int32)
    det = Detection(float(centre[0]), float(centre[1]), float(radius), 2463.0, blob)
    z = np.array([2.0 + 0.01 * k, 0.3])
    return BallFrameResult(
        frame=k,
        stamp_ns=k * 33_333_333,
        state=TrackState.TRACKING,
        hue=intervals[0],
        acd=acd if k % 10 == 0 else None,  # ACD re-runs periodically
        odm=OdmResult(mask, det),
        measurement=z,
        measurement_cov=np.diag([0.02, 0.005]),
        track=TrackEstimate(k * 33_333_333, np.array([2.0, 0.3, 0.1, 0.0]), np.eye(4) * 0.01),
        innovation=Innovation(np.array([0.02, -0.01]), np.eye(2) * 0.02, 0.9),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--quality", type=int, default=80)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    frames = [field_frame(rng, k) for k in range(args.frames)]
    results = [frame_result(rng, k, c, r) for k, (_, c, r) in enumerate(frames)]
    truth = ball.BallTruthView(2.0, 0.3, 260.0, 300.0, 28.0, 1.0)

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.rrd"
        rec = rr.RecordingStream("tracklens_bench")
        rec.set_sinks(rr.FileSink(path), default_blueprint=ball.blueprint())
        ball.log_static(rec, PinholeCamera(W, H, 520.0, 520.0, 320.0, 240.0, 0.8, 40.0))
        rec.flush()
        base = path.stat().st_size

        t_total, t_acd, t_jpeg, jpeg_bytes, cpu = [], [], [], [], []
        for k, ((img, _, _), res) in enumerate(zip(frames, results, strict=True)):
            t0 = time.perf_counter()
            jpg = ball.encode_jpeg(img, args.quality)
            t_jpeg.append(time.perf_counter() - t0)
            jpeg_bytes.append(len(jpg))
            rec.set_time("frame", sequence=k)
            rec.set_time("sensor_time", timestamp=np.datetime64(res.stamp_ns, "ns"))
            t0, c0 = time.perf_counter(), time.thread_time()
            ball.log_frame(rec, res, img, truth, jpeg_quality=args.quality)
            dt = time.perf_counter() - t0
            cpu.append(time.thread_time() - c0)
            (t_acd if res.acd is not None else t_total).append(dt)
        rec.flush()
        rec.disconnect()
        size = path.stat().st_size - base

    def ms(xs: list[float], q: float) -> float:
        return 1e3 * float(np.quantile(xs, q))

    every = t_total + t_acd
    print(f"log_frame, {W}x{H}, JPEG quality {args.quality}, {args.frames} frames:")
    print(
        f"  all frames      median {ms(every, 0.5):.2f} ms  p90 {ms(every, 0.9):.2f} ms  "
        f"mean {1e3 * statistics.fmean(every):.2f} ms   (budget 3 ms)"
    )
    print(
        f"  thread CPU      median {ms(cpu, 0.5):.2f} ms  (less sensitive to other load on the box)"
    )
    print(f"  without ACD     median {ms(t_total, 0.5):.2f} ms  p90 {ms(t_total, 0.9):.2f} ms")
    print(f"  with ACD (1/10) median {ms(t_acd, 0.5):.2f} ms  (12 candidates, foreground mask)")
    print(f"  of which JPEG   median {ms(t_jpeg, 0.5):.2f} ms")
    print(f"JPEG bytes/frame  mean {statistics.fmean(jpeg_bytes) / 1024:.1f} KiB")
    print(f".rrd bytes/frame  mean {size / args.frames / 1024:.1f} KiB (all entities)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
