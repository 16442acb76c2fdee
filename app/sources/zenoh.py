"""`--source zenoh`: a robot's ROS 2 topics, live over zenoh, and its command topics.

A recording (app.sources.mcap) feeds the same decoding (`decoded`, `Ros2Codec`) with the bytes
as they were received, so it replays exactly as the robot was heard. A sample that does not
decode is an event naming the topic and the fault, never the end of the run.
"""

from __future__ import annotations

import asyncio
import dataclasses
import math
import os
import sys
import time
from collections.abc import AsyncIterator, Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, TypedDict

from tracklens.app import health as h
from tracklens.app.config import ConfigError, RosConfig, load_ros_config
from tracklens.app.errors import UserError
from tracklens.app.health import Health
from tracklens.app.options import RunOptions, ZenohOptions
from tracklens.app.sources.decode_worker import DecodeWorker
from tracklens.app.sources.live import LinkEvent, LiveInbox
from tracklens.app.sources.request import OpenedSource, SourceRequest
from tracklens.app.sources.ros_graph import RUN_CAMERAS, graph_report, needed_topics
from tracklens.app.sources.spec import SourceKind, SourceSpec
from tracklens.app.sources.waiting import WaitNotice, needed_unheard, never_heard
from tracklens.drivers.messages import PanTiltCommand, VelocityCommand
from tracklens.drivers.ros2.keys import topic_path
from tracklens.drivers.ros2.topics import Decoded, RawMessage, Ros2Codec
from tracklens.drivers.ros2.types import COMPRESSED_IMAGE, IMAGE, LASER_SCAN, ODOMETRY
from tracklens.drivers.zenoh_link import (
    DEFAULT_ENDPOINT,
    ZenohLink,
    ZenohLinkError,
    ZenohUnreachableError,
    session_config,
)

if TYPE_CHECKING:
    from typing import Unpack

    import zenoh
    from tracklens.drivers.ros2.keys import KeyStyle


def parse_zenoh(text: str, scenario: str) -> SourceSpec | None:
    return SourceSpec(SourceKind.ZENOH, "") if text == SourceKind.ZENOH else None


GRAPH_TIMEOUT_S = 1.0  # how long a run waits for the robot's graph tokens before it starts


class Listen(TypedDict, total=False):
    """How a session listens (drivers.zenoh_link.session_config's `mode` and `listen`)."""

    mode: str
    listen: Sequence[str]


def open_link(
    zenoh: ZenohOptions,
    ros: RosConfig,
    name: str,
    *,
    wait_s: float = math.inf,
    **listen: Unpack[Listen],
) -> ZenohLink:
    """A zenoh session from `--zenoh-config` / `--zenoh-connect`, loopback by default.

    A session that does not listen is a client of the router it connects to: rmw_zenohd does
    not forward between two of its peers (`peers_failover_brokering: false`), and a robot's
    nodes listen on its localhost only, so a peer on another host would hear nothing. Until
    something listens there, it waits (up to `wait_s`) and says for what; Ctrl-C ends the wait.
    """
    connect = [zenoh.connect] if zenoh.connect else []
    if not connect and zenoh.config is None and not listen:
        connect = [DEFAULT_ENDPOINT]
    try:
        keys = ros.keys()
    except ValueError as e:
        raise UserError(str(e)) from None
    how: Listen = listen if listen or zenoh.config is not None else {"mode": "client"}
    try:
        config = session_config(connect=connect, config_file=zenoh.config, **how)
        return _opened(config, keys, name, connect, wait_s)
    except ZenohLinkError as e:
        raise UserError(str(e)) from None


WAIT_NOTICE_S = 5.0  # how often a client waiting for its router says so


def _opened(
    config: zenoh.Config, keys: KeyStyle, name: str, connect: Sequence[str], wait_s: float
) -> ZenohLink:
    """The session, opened once something listens at `connect` (a client waits for it)."""
    try:
        where = ", ".join(connect) or "the config's endpoints"
        return _opened_waiting(config, keys, name, where, wait_s)
    except KeyboardInterrupt:  # wherever in the wait it lands
        print("tracklens: stopped by SIGINT while waiting for the zenoh router", file=sys.stderr)
        raise SystemExit(130) from None


def _opened_waiting(
    config: zenoh.Config, keys: KeyStyle, name: str, where: str, wait_s: float
) -> ZenohLink:
    start, told = time.monotonic(), -math.inf
    while True:
        try:
            return ZenohLink.open(config, keys, name)
        except ZenohUnreachableError:
            now = time.monotonic()
            if now - told >= WAIT_NOTICE_S:
                print(
                    f"tracklens: waiting for a zenoh router at {where} (is the robot's"
                    " rmw_zenohd running there?); Ctrl-C to stop",
                    file=sys.stderr,
                    flush=True,
                )
                told = now
            if now - start >= wait_s:
                raise ZenohLinkError(
                    f"no zenoh router at {where} within {wait_s:g} s: is the robot's router"
                    " (rmw_zenohd) running there, and reachable?"
                ) from None


def decode_fault(health: Health, raw: RawMessage, error: Exception) -> LinkEvent | None:
    """Count a sample that did not decode; the event telling it, when it is worth telling."""
    text = health.fault(raw.topic, h.decode_fault_kind(error), f"bad sample: {error}")
    return None if text is None else LinkEvent(raw.stamp_ns, text, "WARN")


class ZenohSource:
    """The robot's sensor topics, decoded on a worker thread (app.sources.decode_worker) and
    handed to the loop. In the rmw_zenoh style it first reads the robot's graph: its nodes, its
    distro (when `ros.distro` is "auto") and the `needed` topics (see app.sources.ros_graph) that
    nobody publishes."""

    def __init__(
        self,
        link: ZenohLink,
        codec: Ros2Codec,
        health: Health | None = None,
        *,
        ros: RosConfig | None = None,
        needed: list[tuple[str, ...]] | None = None,
        cameras: tuple[str, ...] = RUN_CAMERAS["ball"],
    ) -> None:
        self.link = link
        self.cameras = cameras  # the camera_ids subscribed to
        self.codec = codec
        self.health = health or Health()
        self.ros = ros or RosConfig()
        self.needed = needed if needed is not None else needed_topics(codec.topics, "ball")
        self.inbox: LiveInbox | None = None
        self.decoder: DecodeWorker | None = None
        self.heard: set[str] = set()  # topics a sample came on (decoded or not)
        self._graph_events: list[tuple[str, str]] | None = None

    def start(self) -> None:
        """Read the robot's graph once and choose the distro, before any endpoint is declared;
        its events are told when the messages start. Noted in the health summary."""
        if self._graph_events is not None:
            return
        self._graph_events = []
        if not self.link.rmw:
            return
        graph = self.link.graph(GRAPH_TIMEOUT_S)
        domain_id, domain_source = self.ros.domain()
        style = self.link.style  # the robot's names are under its namespace
        needed = [tuple(topic_path(style, t) for t in options) for options in self.needed]
        report = graph_report(graph, self.ros.distro, needed, style.domain_id)
        self.link.use_distro(report.distro)
        self.health.note("ros", report.summary(domain_id, domain_source))
        self._graph_events = list(report.events)

    def read_graph(self) -> list[tuple[str, str]]:
        """`start`, then the events the graph gave."""
        self.start()
        return list(self._graph_events or [])

    async def messages(self) -> AsyncIterator[object]:
        inbox = self.inbox = LiveInbox(asyncio.get_running_loop())
        for level, text in await asyncio.to_thread(self.read_graph):
            inbox.event(text, level)
            if level == "WARN":  # each names its fix: on the terminal too, not the .rrd alone
                print(f"tracklens: warning: {text}", file=sys.stderr, flush=True)

        def on_raw(raw: RawMessage) -> None:
            self.heard.add(raw.topic)
            try:
                decoded = self.codec.decode(raw)
            except Exception as e:  # nothing escapes into zenoh's thread
                event = decode_fault(self.health, raw, e)
                if event is not None:
                    inbox.event(event.text, event.level)
                return
            for message in decoded:
                inbox.push(message)

        def on_robot(name: str, alive: bool) -> None:
            if alive:
                inbox.event(f"robot {name} is here (zenoh liveliness)")
                return
            text = self.health.fault("zenoh", h.ROBOT_GONE, f"robot {name} (zenoh liveliness)")
            inbox.event(text or f"robot {name} is gone (zenoh liveliness)", "WARN")

        self.decoder = DecodeWorker(on_raw)  # off zenoh's threads: a slow decode holds nothing
        self.link.subscribe(self.codec.subscriptions(self.cameras), self.decoder.submit)
        self.link.watch("robot", on_robot)
        self.link.announce("tracker")
        notice = WaitNotice(list(self.link.subscribed.values()), self.link.endpoints)
        async for message in inbox:
            line = notice.due(bool(self.heard))
            if line is not None:
                print(f"tracklens: {line}", file=sys.stderr, flush=True)
            yield message

    def never_heard(self) -> list[str]:
        """The subscribed topics no sample came on, with their keys."""
        return never_heard(self.link.subscribed, set(self.heard))

    def count_unheard(self) -> None:
        """Each thing the pipeline needs that was never heard, as a fault in the summary."""
        for stream in needed_unheard(self.needed, set(self.heard)):
            self.health.fault(stream, h.NEVER_HEARD)

    def close(self) -> None:
        self.link.close()
        if self.decoder is not None:
            self.decoder.close()


class ZenohCommands:
    """The run's commands, published as soon as they are computed (the CommandPort)."""

    def __init__(self, link: ZenohLink, codec: Ros2Codec) -> None:
        self.link = link
        self.codec = codec

    def command_velocity(self, command: VelocityCommand) -> None:
        for raw in self.codec.encode(command):
            self.link.publish(raw)

    def command_pan_tilt(self, command: PanTiltCommand) -> None:
        for raw in self.codec.encode(command):
            self.link.publish(raw)


def link_name(role: str) -> str:
    return f"{role}-{os.getpid()}"


# the [ros.topics] key a message of each type could be read from
TOPIC_KEY_OF_TYPE = {
    IMAGE: "camera",
    COMPRESSED_IMAGE: "camera",
    ODOMETRY: "odom",
    LASER_SCAN: "scan",
}


def _name_it(health: Health, raw: RawMessage) -> None:
    """A note for the summary where an unknown topic carries what a run reads (a robot's or a
    bag's own names): the [ros.topics] key that would take it."""
    key = TOPIC_KEY_OF_TYPE.get(raw.ros_type)
    if key is None:
        return
    name = raw.topic.strip("/")
    if raw.ros_type == COMPRESSED_IMAGE:
        name = name.removesuffix("/compressed")
    health.note(f"{raw.topic} ({raw.ros_type})", f'to read it, [ros.topics] {key} = "{name}"')


def decoded(
    raws: Iterable[RawMessage], codec: Ros2Codec, health: Health
) -> Iterator[Decoded | LinkEvent]:
    """The messages in `raws`; samples that do not decode, and topics the codec does not know,
    are counted and told (an event when worth telling), never the end of the stream."""
    for raw in raws:
        if not codec.knows(raw.topic):
            text = health.fault(raw.topic, h.UNKNOWN_TOPIC, f"{raw.ros_type}, ignored")
            if text is not None:
                yield LinkEvent(raw.stamp_ns, text, "WARN")
                _name_it(health, raw)
            continue
        try:
            decoded = codec.decode(raw)
        except Exception as e:  # a decoder's bug is a counted fault too
            event = decode_fault(health, raw, e)
            if event is not None:
                yield event
            continue
        yield from decoded


def robot_codec(request: SourceRequest) -> Ros2Codec:
    """The robot's topics (`[ros]` of `--config`, under `--robot`'s namespace), decoded within
    the request's image limits."""
    ros = robot_ros(request.options)
    return Ros2Codec(ros.topics, image_limits=request.image_limits)


def robot_ros(options: RunOptions) -> RosConfig:
    """`[ros]` of `--config`, its topics under `--robot`'s namespace when one is given."""
    try:
        ros = load_ros_config(options.config)
    except ConfigError as e:
        raise UserError(str(e)) from None
    if options.robot:  # one robot of a team: its topics under its namespace
        ros = dataclasses.replace(ros, namespace=options.robot)
    return ros


def open_zenoh(request: SourceRequest) -> OpenedSource:
    """The robot: its topics live, and its command topics for the run's commands (a client of
    the robot's router, or of the field's for a team)."""
    ros = robot_ros(request.options)
    codec = Ros2Codec(ros.topics, image_limits=request.image_limits)
    link = open_link(request.options.zenoh, ros, link_name("tracker"))
    needed = needed_topics(ros.topics, request.pipeline)
    cameras = RUN_CAMERAS[request.pipeline]
    live = ZenohSource(link, codec, request.health, ros=ros, needed=needed, cameras=cameras)
    return OpenedSource(live.messages(), live=live, commands=ZenohCommands(link, codec), robot=live)
