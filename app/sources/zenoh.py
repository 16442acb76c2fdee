"""ROS 2 streams for a run: live over zenoh, or replayed from a recording (MCAP, a bag folder).

Both feed the same decoder (`Ros2Codec`) with the bytes as they were received, so a recording
replays exactly as the robot was heard. A sample that does not decode is an event naming the
topic and the fault, never the end of the run.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
from collections.abc import AsyncIterator, Iterable, Iterator
from pathlib import Path
from typing import Any

from tracklens.app import health as h
from tracklens.app.config import RosConfig
from tracklens.app.errors import UserError
from tracklens.app.health import Health
from tracklens.app.sources.decode_worker import DecodeWorker
from tracklens.app.sources.live import LinkEvent, LiveInbox
from tracklens.app.sources.ros_graph import graph_report, needed_topics
from tracklens.app.sources.waiting import WaitNotice, needed_unheard, never_heard
from tracklens.drivers.messages import PanTiltCommand, VelocityCommand
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.zenoh_link import DEFAULT_ENDPOINT, ZenohLink, ZenohLinkError, session_config

GRAPH_TIMEOUT_S = 1.0  # how long a run waits for the robot's graph tokens before it starts


def open_link(args: argparse.Namespace, ros: RosConfig, name: str, **listen) -> ZenohLink:
    """A zenoh session from `--zenoh-config` / `--zenoh-connect`, loopback by default."""
    connect = [args.zenoh_connect] if getattr(args, "zenoh_connect", None) else []
    if not connect and args.zenoh_config is None and not listen:
        connect = [DEFAULT_ENDPOINT]
    try:
        keys = ros.keys()
    except ValueError as e:
        raise UserError(str(e)) from None
    try:
        config = session_config(connect=connect, config_file=args.zenoh_config, **listen)
        return ZenohLink.open(config, keys, name)
    except ZenohLinkError as e:
        raise UserError(str(e)) from None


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
    ) -> None:
        self.link = link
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
        report = graph_report(graph, self.ros.distro, self.needed, self.link.style.domain_id)
        self.link.use_distro(report.distro)
        self.health.note("ros", report.summary(domain_id, domain_source))
        self._graph_events = list(report.events)

    def read_graph(self) -> list[tuple[str, str]]:
        """`start`, then the events the graph gave."""
        self.start()
        return list(self._graph_events or [])

    async def messages(self) -> AsyncIterator[Any]:
        inbox = self.inbox = LiveInbox(asyncio.get_running_loop())
        for level, text in await asyncio.to_thread(self.read_graph):
            inbox.event(text, level)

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
        self.link.subscribe(self.codec.subscriptions(), self.decoder.submit)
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


def check_recording(path: Path) -> dict:
    """The recording's summary, or a UserError naming what is wrong with the file."""
    from tracklens.drivers.recording import RecordingError, recording_summary

    try:
        return recording_summary(path)
    except RecordingError as e:
        raise UserError(str(e)) from None


def link_name(role: str) -> str:
    return f"{role}-{os.getpid()}"


def decoded(raws: Iterable[RawMessage], codec: Ros2Codec, health: Health) -> Iterator[Any]:
    """The messages in `raws`; samples that do not decode, and topics the codec does not know,
    are counted and told (an event when worth telling), never the end of the stream."""
    for raw in raws:
        if not codec.knows(raw.topic):
            text = health.fault(raw.topic, h.UNKNOWN_TOPIC, f"{raw.ros_type}, ignored")
            if text is not None:
                yield LinkEvent(raw.stamp_ns, text, "WARN")
            continue
        try:
            decoded = codec.decode(raw)
        except Exception as e:  # a decoder's bug is a counted fault too
            event = decode_fault(health, raw, e)
            if event is not None:
                yield event
            continue
        yield from decoded


def recorded_messages(path: Path, codec: Ros2Codec, health: Health | None = None) -> Iterator[Any]:
    """A recording's messages, decoded in log-time order (see `decoded`); a cut file ends the
    replay with an event saying where."""
    from tracklens.drivers.recording import RecordingError, read_recording

    health = health or Health()
    last = [0]

    def stamped(raws: Iterable[RawMessage]) -> Iterator[RawMessage]:
        for raw in raws:
            last[0] = raw.stamp_ns
            yield raw

    try:
        yield from decoded(stamped(read_recording(path)), codec, health)
    except RecordingError as e:
        health.fault(str(path), h.RECORDING_CUT, str(e))
        yield LinkEvent(last[0], str(e), "ERROR")
