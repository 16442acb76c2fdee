"""`tracklens sim-robot`: the simulator as a separate robot process on zenoh.

It publishes what a ROS 2 robot would (camera images, odometry, laser scans, pan/tilt joint
states) in real time, stamped by the wall clock as a robot's ROS time is, and obeys the velocity
and pan/tilt commands it receives. Like a real base it stops by itself when no velocity command
has come for BASE_TIMEOUT_S. It listens as a zenoh router on 127.0.0.1:7447 by default, so
`tracklens run --source zenoh` finds it with no configuration.
"""

from __future__ import annotations

import asyncio
import dataclasses
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict

from tracklens.app.config import ConfigError, RosConfig, load_ros_config
from tracklens.app.errors import UserError
from tracklens.app.options import SimRobotOptions
from tracklens.app.outputs.progress import Progress
from tracklens.app.signals import stop_on_signals
from tracklens.app.sources.live import stream_of
from tracklens.app.sources.zenoh import link_name, open_link
from tracklens.drivers.messages import SENSOR_MESSAGES, PanTiltCommand, VelocityCommand
from tracklens.drivers.ros2.codec import DecodeError
from tracklens.drivers.ros2.topics import Decoded, RawMessage, Ros2Codec
from tracklens.drivers.sim import DEFAULT_SCENARIO
from tracklens.drivers.zenoh_link import DEFAULT_ENDPOINT, ZenohLink

if TYPE_CHECKING:
    from typing import Unpack

    from tracklens.drivers.sim import BallSimulator
    from tracklens.drivers.sim.indoor import FollowSimulator

    RobotSimulator = BallSimulator | FollowSimulator

BASE_TIMEOUT_S = 0.5  # the base's own watchdog: no velocity command for this long, it stops
# The simulator this far behind real time (an overloaded machine, or two cameras to render): the
# robot's clock slips by the lag instead of sending a burst of old messages.
LATE_S = 0.1


@dataclass
class RobotSummary:
    published: Counter = field(default_factory=Counter)
    received: Counter = field(default_factory=Counter)  # commands by kind
    turning: int = 0  # velocity commands with a non-zero turn or speed
    bad_commands: int = 0
    base_timeouts: int = 0
    slips: int = 0  # times the simulator fell LATE_S behind real time and the clock slipped
    slipped_s: float = 0.0  # their total
    interrupted: str | None = None
    events: list[str] = field(default_factory=list)


class BallLook(TypedDict, total=False):
    """The ball simulator's ball and light (BallSimulator's keywords; the indoor one takes none)."""

    ball_hue: int
    ball_saturation: int
    light: float


def simulator_for(scenario: str, seed: int, **ball: Unpack[BallLook]) -> RobotSimulator:
    """The ball or the indoor simulator, by the scenario's name."""
    from tracklens.drivers.sim import SCENARIOS, BallSimulator
    from tracklens.drivers.sim.indoor import FOLLOW_SCENARIOS, FollowSimulator

    if scenario in SCENARIOS:
        return BallSimulator(scenario, seed=seed, **ball)
    if scenario in FOLLOW_SCENARIOS:
        return FollowSimulator(scenario, seed=seed)
    known = ", ".join([*SCENARIOS, *FOLLOW_SCENARIOS])
    raise ValueError(f"unknown scenario '{scenario}' (known: {known})")


class _Commands:
    """What the robot has been told, applied in the loop's thread."""

    def __init__(self, sim: RobotSimulator, summary: RobotSummary) -> None:
        self.sim = sim
        self.summary = summary
        self.last_velocity_s: float | None = None
        self.moving = False

    def apply(self, message: Decoded) -> None:
        if isinstance(message, VelocityCommand):
            self.summary.received["cmd_vel"] += 1
            self.moving = bool(message.linear_x or message.linear_y or message.angular_z)
            self.summary.turning += self.moving
            self.last_velocity_s = time.monotonic()
            self.sim.command_velocity(message)
        elif isinstance(message, PanTiltCommand) and hasattr(self.sim, "command_pan_tilt"):
            self.summary.received["pan_tilt"] += 1
            self.sim.command_pan_tilt(message)

    def base_watchdog(self, stamp_ns: int) -> None:
        if not self.moving or self.last_velocity_s is None:
            return
        if time.monotonic() - self.last_velocity_s > BASE_TIMEOUT_S:
            self.sim.command_velocity(VelocityCommand.stop(stamp_ns, "base timeout"))
            self.moving = False
            self.summary.base_timeouts += 1
            self.summary.events.append(f"base stopped itself: no command for {BASE_TIMEOUT_S} s")


async def serve(
    sim: RobotSimulator,
    link: ZenohLink,
    codec: Ros2Codec,
    *,
    duration_s: float | None = None,
    progress: Progress | None = None,
) -> RobotSummary:
    """Publish the simulator's streams paced by their stamps until the scenario ends or a
    signal arrives; apply the commands that come back."""
    loop = asyncio.get_running_loop()
    summary = RobotSummary()
    commands = _Commands(sim, summary)

    def on_raw(raw: RawMessage) -> None:
        try:
            decoded = codec.decode(raw)
        except DecodeError as e:
            summary.bad_commands += 1
            summary.events.append(f"bad command on {raw.topic}: {e}")
            return
        for message in decoded:
            loop.call_soon_threadsafe(commands.apply, message)

    def on_tracker(name: str, alive: bool) -> None:
        text = f"tracker {name} is {'here' if alive else 'gone'}"
        loop.call_soon_threadsafe(summary.events.append, text)

    link.subscribe(codec.publications(), on_raw)
    link.announce("robot")
    link.watch("tracker", on_tracker)
    start_wall, start_mono = 0, 0.0
    first: int | None = None
    previous_ns: int | None = None
    with stop_on_signals() as stopped:
        for message in sim.stream(duration_s):
            if stopped.is_set():
                break
            if not isinstance(message, SENSOR_MESSAGES):
                continue  # the simulator's truth stays in this process
            if first is None:  # the clock starts with the first message: after the set-up
                first, start_wall, start_mono = message.stamp_ns, time.time_ns(), time.monotonic()
            offset_ns = message.stamp_ns - first
            new_instant, previous_ns = message.stamp_ns != previous_ns, message.stamp_ns
            delay = start_mono + offset_ns / 1e9 - time.monotonic()
            # behind real time: stamps and pacing move on by the lag (between instants only, so
            # a camera pair keeps one stamp)
            if delay < -LATE_S and new_instant:
                start_mono -= delay
                start_wall -= int(delay * 1e9)
                summary.slips += 1
                summary.slipped_s -= delay
                delay = 0.0
            await asyncio.sleep(max(delay, 0.0))  # also runs the commands that arrived
            commands.base_watchdog(start_wall + offset_ns)
            stamped = dataclasses.replace(message, stamp_ns=start_wall + offset_ns)
            for raw in codec.encode(stamped):
                link.publish(raw)
            summary.published[stream_of(message)] += 1
            if progress is not None:
                progress.count(stream_of(message))
    summary.interrupted = stopped.name
    return summary


def robot_topics(config: Path | None) -> tuple[RosConfig, Ros2Codec]:
    """`[ros]` of `--config` and its codec; a mistake in the file is a UserError."""
    try:
        ros = load_ros_config(config)
    except ConfigError as e:
        raise UserError(str(e)) from None
    return ros, Ros2Codec(ros.topics)


def sim_robot_command(options: SimRobotOptions) -> int:
    """`tracklens sim-robot`: the simulator on zenoh as a router, until its scenario ends."""

    s = options.sim
    scenario = s.scenario or DEFAULT_SCENARIO
    try:
        sim = simulator_for(
            scenario, s.seed, ball_hue=s.ball_hue, ball_saturation=s.ball_saturation, light=s.light
        )
    except ValueError as e:
        raise UserError(str(e)) from None
    ros, codec = robot_topics(options.config)
    listen = [] if options.zenoh.config else [options.listen or DEFAULT_ENDPOINT]
    link = open_link(options.zenoh, ros, link_name("sim-robot"), mode="router", listen=listen)
    where = ", ".join(listen) or f"the endpoints of {options.zenoh.config}"
    print(f"tracklens sim-robot: {scenario} on {where} ({ros.key_style} keys)", file=sys.stderr)
    progress = Progress("sim-robot")
    try:
        summary = asyncio.run(
            serve(sim, link, codec, duration_s=options.duration_s, progress=progress)
        )
    finally:
        link.close()
    progress.done()
    received = ", ".join(f"{k} {n}" for k, n in sorted(summary.received.items())) or "none"
    print(
        f"tracklens sim-robot: commands received: {received}; {summary.turning} moving,"
        f" {summary.bad_commands} bad, {summary.base_timeouts} base timeouts;"
        f" real time slipped {summary.slips} times, by {summary.slipped_s:.1f} s in all"
    )
    for event in summary.events:
        print(f"tracklens sim-robot: {event}")
    return 130 if summary.interrupted == "SIGINT" else 0
