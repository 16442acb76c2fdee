"""Bytes and milliseconds per camera frame for each video mode (`--video jpeg|h264|raw`).

Run: `.venv/bin/python -m bench.bench_video [--frames 150]`.
On the default scenario (`tracklens run`: the ball simulator's exp1, 640x480) and on the
follower's two pan/tilt cameras (known_colour). Bytes: the logged payload (the JPEG blob, the
H.264 sample, the raw buffer), mean and, for H.264, keyframes and the other frames apart; ms: the
encode in the logging thread (`blueprints.video.FrameLogger.archetype`), mean and 95th
percentile. What a `.rrd` then holds per frame also has the mask and the overlays (see
`bench.bench_logging`).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict

import numpy as np
from tracklens.blueprints.video import VIDEO_MODES, FrameLogger
from tracklens.drivers.messages import CameraFrame


def ball_frames(n: int) -> dict[str, list[np.ndarray]]:
    from tracklens.drivers.sim import DEFAULT_SCENARIO, BallSimulator

    images = []
    for message in BallSimulator(DEFAULT_SCENARIO).stream():
        if isinstance(message, CameraFrame):
            images.append(message.image)
            if len(images) == n:
                break
    return {f"ball {DEFAULT_SCENARIO}": images}


def follow_frames(n: int) -> dict[str, list[np.ndarray]]:
    from tracklens.drivers.sim.indoor import DEFAULT_FOLLOW_SCENARIO, FollowSimulator

    out: dict[str, list[np.ndarray]] = defaultdict(list)
    for message in FollowSimulator(DEFAULT_FOLLOW_SCENARIO).stream():
        if isinstance(message, CameraFrame):
            out[f"follow {message.camera_id}"].append(message.image)
            if min(len(v) for v in out.values()) >= n and len(out) == 2:
                break
    return {k: v[:n] for k, v in out.items()}


def payload(archetype) -> tuple[int, bool]:
    """Bytes of the frame's data, and whether it is a keyframe (H.264)."""
    for field in ("blob", "sample", "buffer"):
        batch = getattr(archetype, field, None)
        if batch is not None:
            size = len(batch.as_arrow_array().to_pylist()[0])
            key = getattr(archetype, "is_keyframe", None)
            return size, bool(key is not None and key.as_arrow_array().to_pylist()[0])
    raise ValueError(f"no payload in {archetype!r}")


def measure(mode: str, images: list[np.ndarray]) -> dict[str, float]:
    logger = FrameLogger(mode)
    sizes, keys, ms = [], [], []
    for image in images:
        t0 = time.perf_counter()
        archetype = logger.archetype("camera", image)
        ms.append(1e3 * (time.perf_counter() - t0))
        size, key = payload(archetype)
        sizes.append(size)
        keys.append(key)
    inter = [s for s, k in zip(sizes, keys, strict=True) if not k]
    key_sizes = [s for s, k in zip(sizes, keys, strict=True) if k]
    return {
        "bytes": statistics.fmean(sizes),
        "key": statistics.fmean(key_sizes) if key_sizes and mode == "h264" else float("nan"),
        "inter": statistics.fmean(inter) if inter and mode == "h264" else float("nan"),
        "ms": statistics.fmean(ms[1:]),  # the first frame opens the encoder
        "p95": float(np.percentile(ms[1:], 95)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=150)
    args = parser.parse_args()
    sources = {**ball_frames(args.frames), **follow_frames(args.frames)}
    print(
        f"{'source':<14} {'size':>9} {'mode':<5} {'KiB/frame':>10} {'key KiB':>8} "
        f"{'other KiB':>9} {'ms/frame':>9} {'p95 ms':>7}"
    )
    for name, images in sources.items():
        h, w = images[0].shape[:2]
        for mode in VIDEO_MODES:
            r = measure(mode, images)
            print(
                f"{name:<14} {f'{w}x{h}':>9} {mode:<5} {r['bytes'] / 1024:10.1f} "
                f"{r['key'] / 1024:8.1f} {r['inter'] / 1024:9.1f} {r['ms']:9.2f} {r['p95']:7.2f}"
            )
    print(
        f"({args.frames} frames each; H.264: libx264 veryfast, zerolatency, one thread, "
        "a keyframe every 30 frames)"
    )


if __name__ == "__main__":
    main()
