"""RSS of a live-style ball run logging to Rerun, over 10,000 frames (it prints figures; not a
test).

    python -m bench.live_rss [--frames 10000] [--every 1000] [--fps 30] [--part-s 60]
        [--no-rerun]

The simulator (exp1, lap after lap, stamps running on) feeds a LiveInbox from its own thread, as
a robot's zenoh callbacks do, one frame at a time as the loop takes them (so no frame is dropped
at the source), at most `--fps` frames a second: a live camera's pace (30: 10,000 frames take
5.6 minutes); `--fps 0` runs as fast as the machine. The loop runs the input checks and the
ball run; its Rerun sink is a live one (newest-wins) writing a .rrd to a temporary folder, in
parts of `--part-s` seconds as a live run's (0: one file; the files are deleted at the end).
Prints the process's RSS every `--every` frames and its growth from frame 1,000 to the last (the
target: flat within 10 %).
"""

from __future__ import annotations

import argparse
import asyncio
import tempfile
import threading
import time
from pathlib import Path

from tracklens.app.health import Health
from tracklens.app.options import LIVE_PART_S
from tracklens.app.outputs.rerun_sink import RerunSink, open_recording
from tracklens.app.runs.ball import BallRun
from tracklens.app.sources.checks import InputChecks, checked
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.app.sources.live import LiveInbox
from tracklens.app.sources.time_sanity import TimeSanity
from tracklens.blueprints import ball as ball_blueprint
from tracklens.blueprints.items import ItemLog
from tracklens.blueprints.video import FrameLogger
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.sim import BallSimulator
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline

from bench.soak import laps, rss_mib


class Robot(threading.Thread):
    """Pushes the messages into the inbox; after each frame, waits until the loop took it."""

    def __init__(self, inbox: LiveInbox, frames: int, seed: int, fps: float) -> None:
        super().__init__(name="rss-robot", daemon=True)
        self.inbox, self.frames, self.seed = inbox, frames, seed
        self.period_s = 1.0 / fps if fps > 0 else 0.0
        self.taken = threading.Semaphore(0)
        self.stopped = threading.Event()

    def run(self) -> None:
        sent = 0
        started = time.monotonic()
        try:
            for message in laps(self.seed):
                if sent >= self.frames or self.stopped.is_set():
                    return
                if isinstance(message, CameraFrame) and self.period_s:
                    time.sleep(max(0.0, started + sent * self.period_s - time.monotonic()))
                self.inbox.push(message)
                if isinstance(message, CameraFrame):
                    sent += 1
                    while not self.taken.acquire(timeout=0.5) and not self.stopped.is_set():
                        pass
        finally:
            self.inbox.close()


async def measure(
    frames: int, every: int, seed: int, fps: float, folder: Path, rerun: bool, part_s: float
) -> list:
    sim = BallSimulator("exp1", seed=seed)
    pipeline = BallPipeline(  # as a live run builds it: the colour search off the loop
        BallPipelineConfig(ball_radius_m=sim.ball_radius_m),
        pinhole_from_sim(sim.camera),
        search_elsewhere=True,
    )
    sink = None
    if rerun:
        rec = open_recording(
            "tracklens-live-rss",
            save=folder / "live.rrd",
            connect=None,
            blueprint=ball_blueprint.blueprint(),
            properties={},
            recording_name="live rss",
            part_s=part_s or None,
        )
        log_frames = FrameLogger()
        ball_blueprint.log_static(rec, pipeline.camera, log_frames, sim.ball_radius_m)
        sink = RerunSink(rec, ItemLog(log_frames))  # live: newest-wins, as on a robot
    health = Health()
    run = BallRun(pipeline, "live rss", sink, None, health=health)
    inbox = LiveInbox(asyncio.get_running_loop())
    robot = Robot(inbox, frames, seed, fps)
    samples: list[tuple[int, float, float]] = []
    started = time.monotonic()
    robot.start()
    try:
        async for message in checked(inbox, InputChecks(health, time=TimeSanity(live=True))):
            run.handle(message)
            if isinstance(message, CameraFrame):
                robot.taken.release()
                n = run.summary.frames
                if n % every == 0 and (not samples or samples[-1][0] != n):
                    samples.append((n, rss_mib(), time.monotonic() - started))
                    print(f"live_rss: frame {n:6d}: RSS {samples[-1][1]:7.1f} MiB", flush=True)
        run.finish()
    finally:
        robot.stopped.set()
        if sink is not None:
            dropped = sink.dropped
            sink.close()
            print(f"live_rss: sink: {sink.logged} items logged, {dropped} dropped (newest-wins)")
            print(f"live_rss: {len(sink.recording.files)} file parts")
    return samples


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10_000)
    parser.add_argument("--every", type=int, default=1_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fps", type=float, default=30.0, help="the camera's rate (0: unpaced)")
    parser.add_argument(
        "--part-s", type=float, default=LIVE_PART_S, help="file part length, s (0: one file)"
    )
    parser.add_argument("--no-rerun", action="store_true", help="log nothing (the baseline)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="tracklens-rss-") as tmp:
        samples = asyncio.run(
            measure(
                args.frames,
                args.every,
                args.seed,
                args.fps,
                Path(tmp),
                not args.no_rerun,
                args.part_s,
            )
        )
    first = next((s for s in samples if s[0] >= 1_000), None)
    if first is None or samples[-1][0] == first[0]:
        raise SystemExit("live_rss: too few frames for a growth figure (run at least 2,000)")
    last = samples[-1]
    growth = 100.0 * (last[1] - first[1]) / first[1]
    rate = (last[0] - first[0]) / max(last[2] - first[2], 1e-9)
    print(
        f"live_rss: RSS {first[1]:.1f} MiB at frame {first[0]}, {last[1]:.1f} MiB at frame"
        f" {last[0]}: {growth:+.1f} % ({rate:.0f} frames/s; target: within 10 %)"
    )


if __name__ == "__main__":
    main()
