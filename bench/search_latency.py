"""Command latency while the colour search runs: inline (every frame waits on it) against off
the control loop (app.runs.colour_search), the way a live run does it.

A robot thread pushes frames at 30 Hz and odometry at 50 Hz into the live inbox, in real time;
the loop runs the ball pipeline and sends a command per frame. The latency of a command is the
time from its frame's arrival to the command. ACD is re-run every `--acd-period` frames (the
default run: 150) so that a short run has many searches. Printed per mode: latency p50, p99 and
max, frames dropped (a newer one came first), searches and their own time.

    python -m bench.search_latency [--seconds 20] [--acd-period 30]
        [--video PATH --camera-config TOML | --images 'DIR/**/*.jpg']

`--images` cycles through still images (the RoboCup ones are 608x800, the issue's figure) seen
by an assumed camera of their size (fx 400 px, 0.8 m high, pitched 20 degrees).
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import glob
import threading
import time
from pathlib import Path

import cv2
import numpy as np
from tracklens.app.config import load_pipeline_config, load_world
from tracklens.app.runs.ball import BallRun
from tracklens.app.sources.checks import InputChecks, checked
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.app.sources.live import LiveInbox
from tracklens.drivers.messages import CameraFrame, Odometry, VelocityCommand
from tracklens.drivers.sim import BallSimulator
from tracklens.drivers.video import VideoFileSource
from tracklens.pipelines.ball.acd import AcdResult
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.pipeline import BallPipeline

FRAME_HZ, ODOMETRY_HZ = 30.0, 50.0
IMAGES_MAX = 120


class TimedPort:
    def __init__(self) -> None:
        self.sent: list[tuple[int, int]] = []  # (wall clock ns, the command's frame stamp)

    def command_velocity(self, command: VelocityCommand) -> None:
        self.sent.append((time.time_ns(), command.stamp_ns))


def source_frames(
    args: argparse.Namespace,
) -> tuple[list[np.ndarray], PinholeCamera, BallPipelineConfig]:
    """The frames to replay, the camera and the pipeline's config (ACD every `--acd-period`)."""
    period = {"acd_period_frames": args.acd_period}
    if args.images is not None:
        paths = sorted(glob.glob(args.images, recursive=True))[:IMAGES_MAX]
        if not paths:
            raise SystemExit(f"no images match {args.images}")
        images = [cv2.imread(p) for p in paths]
        h, w = images[0].shape[:2]
        images = [im for im in images if im is not None and im.shape[:2] == (h, w)]
        camera = PinholeCamera(w, h, 400.0, 400.0, w / 2, h / 2, 0.8, 20.0)
        return images, camera, BallPipelineConfig(ball_radius_m=0.11, **period)
    if args.video is None:
        sim = BallSimulator("exp1")
        images = [m.image for m in sim.stream(duration_s=10.0) if isinstance(m, CameraFrame)]
        config = BallPipelineConfig(ball_radius_m=sim.ball_radius_m, **period)
        return images, pinhole_from_sim(sim.camera), config
    world = load_world(args.camera_config)
    images = [f.image for f in VideoFileSource(args.video).frames() if isinstance(f, CameraFrame)]
    config = dataclasses.replace(load_pipeline_config(None, world), **period)
    return images, world.camera, config


def measure(args: argparse.Namespace, elsewhere: bool) -> dict[str, float]:
    images, camera, config = source_frames(args)
    pipeline = BallPipeline(config, camera, search_elsewhere=elsewhere)
    search, search_s = pipeline.colour_search, []

    def timed_search(image: np.ndarray) -> AcdResult:  # inline or on the worker: each one timed
        t0 = time.perf_counter()
        acd = search(image)
        search_s.append(time.perf_counter() - t0)
        return acd

    pipeline.colour_search = timed_search  # type: ignore[method-assign]
    port = TimedPort()
    run = BallRun(pipeline, "bench", commands=port)
    arrived: set[int] = set()  # the frames' stamps: their arrival time (wall clock ns)
    dropped = 0

    async def main() -> None:
        nonlocal dropped
        inbox = LiveInbox(asyncio.get_running_loop())

        def robot() -> None:
            t0, n = time.monotonic(), int(args.seconds * ODOMETRY_HZ)
            for i in range(n):
                t = i / ODOMETRY_HZ
                time.sleep(max(t0 + t - time.monotonic(), 0.0))
                stamp = time.time_ns()
                inbox.push(Odometry(stamp, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
                frame = int(t * FRAME_HZ)
                if i == 0 or int((i - 1) / ODOMETRY_HZ * FRAME_HZ) != frame:
                    arrived.add(stamp)
                    inbox.push(CameraFrame(stamp, "ball", images[frame % len(images)]))
            inbox.close()

        thread = threading.Thread(target=robot)
        thread.start()
        async for message in checked(inbox, InputChecks(run.health)):
            run.handle(message)
        run.finish()
        thread.join()
        dropped = inbox.dropped["frame/ball"]

    asyncio.run(main())
    latency_ms = np.array([(t - s) / 1e6 for t, s in port.sent if s in arrived])
    search_ms = np.array(search_s) * 1e3
    return {
        "frames pushed": len(arrived),
        "commands": len(latency_ms),
        "dropped": dropped,
        "p50": float(np.percentile(latency_ms, 50)),
        "p99": float(np.percentile(latency_ms, 99)),
        "max": float(latency_ms.max()),
        "searches": len(search_ms),
        "search median": float(np.median(search_ms)) if len(search_ms) else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--acd-period", type=int, default=30)
    parser.add_argument("--video", type=Path)
    parser.add_argument("--camera-config", type=Path)
    parser.add_argument("--images", help="a glob of still images, cycled as frames")
    args = parser.parse_args()
    if (args.video is None) != (args.camera_config is None):
        parser.error("--video and --camera-config go together")
    print(f"{args.seconds:g} s at {FRAME_HZ:g} Hz, ACD every {args.acd_period} frames")
    print("mode          pushed  commands  dropped  p50 ms  p99 ms  max ms  searches  search ms")
    for name, elsewhere in (("inline", False), ("off the loop", True)):
        r = measure(args, elsewhere)
        print(
            f"{name:<12}  {r['frames pushed']:>6}  {r['commands']:>8}  {r['dropped']:>7}"
            f"  {r['p50']:>6.1f}  {r['p99']:>6.1f}  {r['max']:>6.1f}  {r['searches']:>8}"
            f"  {r['search median']:>9.0f}"
        )


if __name__ == "__main__":
    main()
