"""`tracklens sim-team`: several simulated robots on one field, in one process, each its own zenoh
participant publishing its sensors under its own namespace (`robot1/camera/image_raw/compressed`,
`robot1/odom`, ...), one ball among them; and the ball's truth on `sim/ball/truth`.

Each robot is a zenoh client of the router this process opens on `--listen`; so are the
trackers of `run --team` (peers connected to one router do not reach each other through it).
The robots follow their scripts (they do not obey commands: the occlusion stretch stays where
the scenario puts it). Rendering several cameras costs more than a frame period on a small
machine, so the simulator's clock slows down rather than skipping frames: every frame is sent,
stamped on the simulator's clock (which starts at the wall clock), and the real-time factor is
reported. Each process's sensors share that clock, as a real team's synchronised clocks would.
"""

from __future__ import annotations

import asyncio
import dataclasses
import heapq
import math
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field

from tracklens.app.options import SimTeamOptions
from tracklens.app.outputs.progress import Progress
from tracklens.app.signals import stop_on_signals
from tracklens.app.sources.live import stream_of
from tracklens.drivers.messages import SENSOR_MESSAGES, CameraFrame, Odometry
from tracklens.drivers.ros2.topics import Ros2Codec
from tracklens.drivers.sim import DEFAULT_CAMERA, BallSimulator, BallTruth
from tracklens.drivers.sim.team import build_team, robot_names
from tracklens.drivers.team_link import TruthPublisher
from tracklens.drivers.team_message import SimBallTruth
from tracklens.drivers.zenoh_link import ZenohLink

SimMessage = CameraFrame | Odometry | BallTruth  # what BallSimulator.stream yields


@dataclass
class TeamSimSummary:
    published: Counter = field(default_factory=Counter)  # by robot/stream
    truths: int = 0
    sim_s: float = 0.0
    wall_s: float = 0.0
    interrupted: str | None = None

    def realtime_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else 0.0


def team_simulators(
    scenario: str, n_robots: int, seed: int, fps: float
) -> dict[str, BallSimulator]:
    """The team's simulators by robot name (seeds seed, seed + 1, ...), cameras at `fps`."""
    if not 0 < fps <= DEFAULT_CAMERA.fps:
        raise ValueError(f"--fps must be in (0, {DEFAULT_CAMERA.fps:g}], got {fps:g}")
    sims = {}
    for i, (name, sc) in enumerate(
        zip(robot_names(n_robots), build_team(scenario, n_robots), strict=True)
    ):
        sim = BallSimulator(sc, seed=seed + i)
        sim.camera = dataclasses.replace(DEFAULT_CAMERA, fps=fps)
        sims[name] = sim
    return sims


def field_truth(truth: BallTruth) -> SimBallTruth:
    """The ball in the field frame, from one robot's truth (robot frame plus its true pose)."""
    c, s = math.cos(truth.robot_theta), math.sin(truth.robot_theta)
    return SimBallTruth(
        truth.stamp_ns,
        truth.robot_x + c * truth.x_m - s * truth.y_m,
        truth.robot_y + s * truth.x_m + c * truth.y_m,
        c * truth.vx - s * truth.vy,
        s * truth.vx + c * truth.vy,
    )


def _tagged(
    name: str, sim: BallSimulator, duration_s: float | None
) -> Iterator[tuple[str, SimMessage]]:
    for message in sim.stream(duration_s):
        yield name, message


def _merged(
    sims: dict[str, BallSimulator], duration_s: float | None
) -> Iterator[tuple[str, SimMessage]]:
    """Every robot's messages, in stamp order (robot order at equal stamps)."""
    tagged = [_tagged(name, sim, duration_s) for name, sim in sims.items()]
    return heapq.merge(*tagged, key=lambda item: item[1].stamp_ns)


async def serve_team(
    sims: dict[str, BallSimulator],
    links: dict[str, ZenohLink],
    truth: TruthPublisher,
    codec: Ros2Codec,
    *,
    duration_s: float | None = None,
    progress: Progress | None = None,
) -> TeamSimSummary:
    """Publish every robot's sensors paced by their stamps, slowing the simulator's clock when
    rendering falls behind, until the scenario ends or a signal arrives."""
    summary = TeamSimSummary()
    first_robot = next(iter(sims))
    for link in links.values():
        link.announce("robot")
    start_wall, start_mono = time.time_ns(), time.monotonic()
    lag_s = 0.0  # how far the simulator's clock has fallen behind the wall clock
    first: int | None = None
    with stop_on_signals() as stopped:
        for robot, message in _merged(sims, duration_s):
            if stopped.is_set():
                break
            first = message.stamp_ns if first is None else first
            offset_ns = message.stamp_ns - first
            delay = start_mono + lag_s + offset_ns / 1e9 - time.monotonic()
            if delay < 0:
                lag_s -= delay
            await asyncio.sleep(max(delay, 0.0))
            stamp = start_wall + offset_ns
            summary.sim_s = offset_ns / 1e9
            if isinstance(message, BallTruth):
                if robot == first_robot:
                    truth.publish(field_truth(dataclasses.replace(message, stamp_ns=stamp)))
                    summary.truths += 1
                continue
            if not isinstance(message, SENSOR_MESSAGES):
                continue
            for raw in codec.encode(dataclasses.replace(message, stamp_ns=stamp)):
                links[robot].publish(raw)
            stream = f"{robot}/{stream_of(message)}"
            summary.published[stream] += 1
            if progress is not None:
                progress.count(stream)
    summary.wall_s = time.monotonic() - start_mono
    summary.interrupted = stopped.name
    return summary


def _wait_for_trackers(router: ZenohLink, n: int, timeout_s: float = 60.0) -> None:
    """Hold the simulator's clock until `n` trackers are alive (so none misses the start)."""
    from tracklens.app.errors import UserError

    alive: set[str] = set()
    changed = threading.Condition()

    def on_tracker(name: str, up: bool) -> None:
        with changed:
            (alive.add if up else alive.discard)(name)
            changed.notify_all()

    router.watch("tracker", on_tracker)
    with changed:
        if not changed.wait_for(lambda: len(alive) >= n, timeout_s):
            raise UserError(f"--wait-trackers {n}: {len(alive)} trackers came in {timeout_s:g} s")
    print(f"tracklens sim-team: {len(alive)} trackers here; streaming", file=sys.stderr)


def sim_team_command(options: SimTeamOptions) -> int:
    """`tracklens sim-team`: a router on `--listen`, a peer session per robot connected to it."""
    from tracklens.app.config import ConfigError, load_ros_config
    from tracklens.app.errors import UserError
    from tracklens.drivers.zenoh_link import DEFAULT_ENDPOINT, ZenohLinkError, session_config

    try:
        sims = team_simulators(options.scenario, options.robots, options.seed, options.fps)
        ros = load_ros_config(options.config)
    except (ValueError, ConfigError) as e:
        raise UserError(str(e)) from None
    endpoint = options.listen or DEFAULT_ENDPOINT
    codec = Ros2Codec(ros.topics)
    links: dict[str, ZenohLink] = {}
    try:
        router = ZenohLink.open(
            session_config(mode="router", listen=[endpoint]), ros.keys(), "sim-team"
        )
        for name in sims:
            style = dataclasses.replace(ros, namespace=name).keys()  # each robot's namespace
            config = session_config(mode="client", connect=[endpoint])
            links[name] = ZenohLink.open(config, style, name)
    except ZenohLinkError as e:
        for link in links.values():
            link.close()
        raise UserError(str(e)) from None
    names = ", ".join(sims)
    print(
        f"tracklens sim-team: {options.scenario} with {names} on {endpoint} at {options.fps:g} fps"
        f" ({ros.key_style} keys, namespaces {names})",
        file=sys.stderr,
    )
    truth = TruthPublisher(router.session)
    if options.wait_trackers:
        _wait_for_trackers(router, options.wait_trackers)
    progress = Progress("sim-team")
    try:
        work = serve_team(
            sims, links, truth, codec, duration_s=options.duration_s, progress=progress
        )
        summary = asyncio.run(work)
    finally:
        truth.close()
        for link in links.values():
            link.close()
        router.close()
    progress.done()
    frames = sum(n for s, n in summary.published.items() if "/frame/" in s)
    print(
        f"tracklens sim-team: {summary.sim_s:.1f} s simulated in {summary.wall_s:.1f} s"
        f" (real-time factor {summary.realtime_factor():.2f}); {frames} frames from"
        f" {len(sims)} robots, {summary.truths} ball truths"
    )
    return 130 if summary.interrupted == "SIGINT" else 0
