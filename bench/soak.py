"""Soak: the ball run live at 30 fps for minutes, with faults injected on a schedule.

The simulator (exp1, lap after lap, stamps running on) plays a robot in its own thread, in real
time: each sensor message goes through the fault injector, is encoded to ROS 2 CDR as a robot
sends it, goes through the raw-payload faults, is decoded as a live run decodes it and pushed
into the LiveInbox. The loop runs the input checks, the ball run (its commands to a port that
times the stops) and the outputs (a Rerun sink on a disabled recording, a CSV in a temporary
folder). Every `--period` seconds the schedule repeats: the camera stops for 2 s, NaN odometry,
stamps backwards and repeated, wrong-size and wrong-encoding images, a corrupt JPEG, a cut and an
empty payload, a wrong ROS type, a burst of frames faster than the pipeline takes them, the
odometry stops for 0.5 s; and hostile input: odometry and an image stamped in 2037, a JPEG
whose header claims 20000x20000 pixels (a decompression bomb).

    python -m bench.soak [--minutes 10] [--period 30] [--seed 0]

Prints: inputs tried, faults injected and counted, crashes, stale stops and recoveries, the
longest time from an input going stale to its stop (wall clock and sensor clock), frames taken
and dropped, memory (RSS) after the warm-up and at the end, and its drift.
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import tempfile
import threading
import time
import traceback
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

from tracklens.app.health import STALE_NS, Health
from tracklens.app.outputs.rerun_sink import RerunSink, open_recording
from tracklens.app.outputs.tracks_csv import TracksWriter
from tracklens.app.runs.ball import BallRun
from tracklens.app.sources.checks import InputChecks, checked
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.app.sources.live import LinkEvent, LiveInbox
from tracklens.app.sources.time_sanity import TimeSanity
from tracklens.app.sources.zenoh import decoded
from tracklens.blueprints import ball as ball_blueprint
from tracklens.blueprints.items import ItemLog
from tracklens.blueprints.video import FrameLogger
from tracklens.drivers.messages import SENSOR_MESSAGES, CameraFrame, VelocityCommand
from tracklens.drivers.ros2.topics import Ros2Codec
from tracklens.drivers.sim import BallSimulator
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline

from bench.faults import Fault, FaultInjector, repeated

IMAGE_TOPIC = "camera/image_raw/compressed"
WARM_UP_S = 30.0
# one cycle of `--period` s (laps of exp1 are 15 s; its ball moves from about 2 s into a lap)
CYCLE = (
    Fault("drop", "frame/ball", 4.0, 2.0),  # the camera stops for 2 s
    Fault("nan", "Odometry", 7.0, 0.2),
    Fault("backwards", "Odometry", 8.0),
    Fault("repeat", "frame/ball", 8.5),
    Fault("resize", "frame/ball", 9.0),
    Fault("grey", "frame/ball", 9.5),
    Fault("corrupt_jpeg", IMAGE_TOPIC, 10.0),
    Fault("truncate", IMAGE_TOPIC, 10.5),
    Fault("empty", "odom", 11.0),
    Fault("wrong_type", "odom", 11.5, 0.1),
    Fault("burst", "frame/ball", 12.0, 1.0),  # 120 frames a second for 1 s
    Fault("drop", "Odometry", 19.0, 0.5),  # the odometry stops
    Fault("future", "Odometry", 14.0),  # hostile: a stamp in 2037
    Fault("future", "frame/ball", 14.5),
    Fault("bomb", IMAGE_TOPIC, 15.0),  # hostile: a JPEG claiming 20000x20000
)


def rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def laps(seed: int) -> Iterator:
    """exp1's sensor messages, lap after lap, the stamps running on."""
    sim = BallSimulator("exp1", seed=seed)
    lap_ns = round(sim.info.duration_s * 1e9)
    lap = 0
    while True:
        for message in sim.stream():
            if isinstance(message, SENSOR_MESSAGES):
                yield dataclasses.replace(message, stamp_ns=message.stamp_ns + lap * lap_ns)
        lap += 1


class TimedPort:
    """The robot: times each stale-input stop against when that input was last pushed."""

    def __init__(self, last_push: dict[str, float]) -> None:
        self.last_push = last_push
        self.commands = 0
        self.late_s: list[float] = []
        self._stale: str | None = None

    def command_velocity(self, command: VelocityCommand) -> None:
        self.commands += 1
        reason = command.reason
        if not reason.startswith("stale input") or "ms" not in reason:
            self._stale = None
            return
        stream = "Odometry" if "odometry" in reason else "frame/ball"
        if stream == self._stale:
            return  # the same stop again, while the input is still stale
        self._stale = stream
        self.late_s.append(time.monotonic() - (self.last_push[stream] + STALE_NS / 1e9))


class Robot(threading.Thread):
    """The simulated robot publishing in real time, faults and all, into the inbox."""

    def __init__(
        self, inbox: LiveInbox, health: Health, minutes: float, period_s: float, seed: int
    ) -> None:
        super().__init__(name="soak-robot", daemon=True)
        self.inbox, self.health, self.seed = inbox, health, seed
        self.duration_s = minutes * 60.0
        schedule = repeated(CYCLE, period_s, self.duration_s)
        self.faults = FaultInjector(f for f in schedule if not f.is_raw())
        self.raw_faults = FaultInjector(f for f in schedule if f.is_raw())
        self.codec = Ros2Codec()
        self.tried: Counter[str] = Counter()
        self.last_push: dict[str, float] = {}
        self.error: str | None = None
        self._stopped = threading.Event()

    def run(self) -> None:
        try:
            self._publish()
        except Exception:
            self.error = traceback.format_exc()
        finally:
            self.inbox.close()

    def _publish(self) -> None:
        t0 = time.monotonic()
        first: int | None = None
        pace_ns = 0  # the stamp the robot's pace follows: a hostile one far ahead does not move it
        for message in self.faults.stream(laps(self.seed)):
            first = message.stamp_ns if first is None else first
            if message.stamp_ns - max(pace_ns, first) < 1_000_000_000:
                pace_ns = message.stamp_ns
            due = t0 + (pace_ns - first) / 1e9
            if due - t0 > self.duration_s or self._stopped.is_set():
                return
            time.sleep(max(due - time.monotonic(), 0.0))
            kind = "frames" if isinstance(message, CameraFrame) else type(message).__name__
            self.tried[kind] += 1
            raws = self.raw_faults.stream(self._encode(message))
            for out in decoded(raws, self.codec, self.health):
                self.inbox.push(out)
                if not isinstance(out, LinkEvent):
                    stream = "frame/ball" if isinstance(out, CameraFrame) else "Odometry"
                    self.last_push[stream] = time.monotonic()

    def _encode(self, message):
        try:
            return self.codec.encode(message)
        except ValueError:  # an image the encoder refuses (grey): sent as it is, in process
            self.inbox.push(message)
            return []

    def stop(self) -> None:
        self._stopped.set()


async def soak(minutes: float, period_s: float, seed: int, folder: Path) -> dict:
    sim = BallSimulator("exp1", seed=seed)
    pipeline = BallPipeline(  # as a live run builds it: the colour search off the loop
        BallPipelineConfig(ball_radius_m=sim.ball_radius_m),
        pinhole_from_sim(sim.camera),
        search_elsewhere=True,
    )
    rec = open_recording(
        "tracklens-soak",
        save=None,
        connect=None,
        blueprint=ball_blueprint.blueprint(),
        properties={},
        recording_name="soak",
    )
    sink = RerunSink(rec, ItemLog(FrameLogger()))  # the ball run's items log themselves
    tracks = TracksWriter(folder / "soak.csv")
    inbox = LiveInbox(asyncio.get_running_loop())
    health = Health()
    robot = Robot(inbox, health, minutes, period_s, seed)
    port = TimedPort(robot.last_push)
    run = BallRun(pipeline, "soak", sink, tracks, commands=port, health=health)
    checks = InputChecks(health, time=TimeSanity(live=True))  # a live source's checks
    memory = {"at start": rss_mib()}
    crashes: list[str] = []
    started = time.monotonic()
    robot.start()
    try:
        async for message in checked(inbox, checks):
            if "after warm-up" not in memory and time.monotonic() - started > WARM_UP_S:
                memory["after warm-up"] = rss_mib()
            run.handle(message)
        run.finish()
    except Exception:
        crashes.append(traceback.format_exc())
        robot.stop()
    finally:
        tracks.close()
        sink.close()
    robot.join(timeout=5.0)
    memory["at end"] = rss_mib()
    if robot.error:
        crashes.append(robot.error)
    return {
        "wall_s": time.monotonic() - started,
        "robot": robot,
        "run": run,
        "port": port,
        "inbox": inbox,
        "sink": sink,
        "memory": memory,
        "crashes": crashes,
    }


def report(r: dict, minutes: float, period_s: float) -> None:
    robot, run, port, inbox, sink = r["robot"], r["run"], r["port"], r["inbox"], r["sink"]
    tried = robot.tried
    injected = robot.faults.applied + robot.raw_faults.applied
    health = run.health
    cases = len(robot.faults.faults) + len(robot.raw_faults.faults)
    print(
        f"soak: {r['wall_s'] / 60:.1f} min at 30 fps (ball run, exp1 laps, live inbox), "
        f"faults every {period_s:.0f} s"
    )
    print(
        f"inputs tried: {sum(tried.values())} ({tried['frames']} frames, "
        f"{tried['Odometry']} odometry)"
    )
    print(f"faulty inputs injected: {sum(injected.values())} ({dict(sorted(injected.items()))})")
    print(
        f"faults counted by the health summary: {health.total_faults()} (bad inputs caught by"
        f" the checks and the decoder); fault cases survived: {cases} of {cases} scheduled"
    )
    print(f"crashes: {len(r['crashes'])}")
    for crash in r["crashes"]:
        print(crash)
    stops = dict(health.stale_stops)
    print(f"stale-input stops: {stops}; recoveries: {dict(health.recoveries)}")
    longest_wall = max(port.late_s, default=float("nan")) * 1e3
    print(
        f"longest from an input going stale to its stop: {longest_wall:.0f} ms wall clock, "
        f"{health.longest_stop_ns / 1e6:.0f} ms sensor clock (limit {STALE_NS / 1e6:.0f} ms)"
    )
    print(
        f"frames run: {run.summary.frames}; dropped (newest wins): {inbox.dropped['frame/ball']};"
        f" log items dropped: {sink.dropped}; commands: {port.commands}"
    )
    memory = r["memory"]
    start = memory.get("after warm-up", memory["at start"])
    drift = 100.0 * (memory["at end"] - start) / start
    print(
        f"memory (RSS): {memory['at start']:.0f} MiB at start, {start:.0f} MiB after the"
        f" {WARM_UP_S:.0f} s warm-up, {memory['at end']:.0f} MiB at the end: drift {drift:+.1f} %"
    )
    for line in health.lines():
        print(f"  health: {line}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--period", type=float, default=30.0, help="seconds between schedules")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        result = asyncio.run(soak(args.minutes, args.period, args.seed, Path(folder)))
    report(result, args.minutes, args.period)


if __name__ == "__main__":
    main()
