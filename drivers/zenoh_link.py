"""Zenoh: ROS 2 CDR samples in and out, on loopback unless configured, and who is alive.

Defaults send nothing beyond 127.0.0.1: multicast scouting is off and a session listens only
where it is told (`sim-robot` on DEFAULT_ENDPOINT, which `run --source zenoh` connects to). A
zenoh config file (`--zenoh-config`) replaces these defaults whole, for real robots, TLS and
access control. Subscriber callbacks run on zenoh's threads: `on_raw` must be thread-safe (the
app hands samples to its loop with `call_soon_threadsafe`).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import zenoh
import zenoh.ext
from tracklens.drivers.ros2.graph import (
    ADMIN_SPACE,
    DEFAULT_QOS,
    NODE,
    PUBLISHER,
    SENSOR_QOS,
    SUBSCRIBER,
    TRANSIENT_LOCAL,
    Entity,
    RobotGraph,
    parse_token,
    type_hash_field,
)
from tracklens.drivers.ros2.keys import (
    KeyStyle,
    dds_type_name,
    parse_rmw_attachment,
    rmw_attachment,
    ros_name,
    subscribe_key,
    topic_key,
)
from tracklens.drivers.ros2.topics import RawMessage
from tracklens.drivers.ros2.types import COMPRESSED_IMAGE, IMAGE

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
ALIVE_PREFIX = "tracklens/alive"  # liveliness: tracklens/alive/<role>/<name>
IMAGE_TYPES = (IMAGE, COMPRESSED_IMAGE)
# zenoh retries a connection at 1, 2, 4, 4... s by default: a tracker started before its robot, or
# a robot restarted, would wait up to 4 s for its camera. We retry every second at most.
CONNECT_RETRY = {"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2}


class ZenohLinkError(Exception):
    """A zenoh session could not be configured or opened; the message says which and why."""


class ZenohUnreachableError(ZenohLinkError):
    """A client's session found nothing listening at its endpoints (yet)."""


# a client gives up opening after this long when nothing listens (zenoh's default, 0, fails at
# once); the app tries again, and says what it waits for
CLIENT_OPEN_TIMEOUT_MS = 1000


def session_config(
    *,
    mode: str = "peer",
    listen: Sequence[str] = (),
    connect: Sequence[str] = (),
    config_file: Path | None = None,
) -> zenoh.Config:
    """The session's config: the user's file as it is, or loopback-only defaults. `connect`
    endpoints are added in both cases (the `--zenoh-connect` shorthand)."""
    try:
        if config_file is not None:
            if not config_file.is_file():
                raise ZenohLinkError(f"{config_file}: no such zenoh config file")
            config = zenoh.Config.from_file(str(config_file))
        else:
            config = zenoh.Config()
            config.insert_json5("mode", json.dumps(mode))
            config.insert_json5("scouting/multicast/enabled", "false")
            config.insert_json5("listen/endpoints", json.dumps(list(listen)))
            config.insert_json5("connect/retry", json.dumps(CONNECT_RETRY))
            if mode == "client":
                config.insert_json5("connect/timeout_ms", json.dumps(CLIENT_OPEN_TIMEOUT_MS))
        if connect or config_file is None:
            config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    except zenoh.ZError as e:
        where = config_file or "the zenoh defaults"
        raise ZenohLinkError(f"{where}: invalid zenoh config: {e}") from None
    return config


def connect_endpoints(config: zenoh.Config) -> list[str]:
    """The endpoints a session connects to (a config may list them per mode: all of them)."""
    endpoints = json.loads(config.get_json("connect/endpoints") or "[]") or []
    if isinstance(endpoints, dict):
        endpoints = [e for per_mode in endpoints.values() for e in per_mode]
    return [str(e) for e in endpoints]


def _stamp_of(sample: zenoh.Sample) -> int:
    """The sample's source time: rmw_zenoh's attachment when it has one (and a time, not below
    0), else now."""
    if sample.attachment is not None:
        try:
            stamp = parse_rmw_attachment(sample.attachment.to_bytes()).source_timestamp_ns
        except ValueError:
            pass
        else:
            if stamp >= 0:
                return stamp
    return time.time_ns()


def node_name(name: str) -> str:
    """A ROS node name from a link name (``tracker-123`` -> ``tracklens_tracker_123``)."""
    return "tracklens_" + "".join(c if c.isalnum() else "_" for c in name)


class ZenohLink:
    """One zenoh session speaking ROS 2 topics in one key style. In the rmw_zenoh style it is
    one ROS node to the robot's graph: a node token, and a publisher (MP) or subscriber (MS)
    token for each endpoint, each publisher with its own GID in the attachment."""

    def __init__(
        self, session: zenoh.Session, style: KeyStyle, name: str, endpoints: Sequence[str] = ()
    ) -> None:
        self.session = session
        self.style = style
        self.name = name
        self.endpoints = tuple(endpoints)  # where it connects to (its config's connect list)
        self.subscribed: dict[str, str] = {}  # topic -> the key expression subscribed to
        self._publishers: dict[str, tuple[zenoh.Publisher, bytes]] = {}  # topic -> (pub, gid)
        self._handles: list = []  # subscribers and tokens, alive as long as the link
        self._sequence = itertools.count(1)
        self.zid = str(session.info.zid())
        self._gid = bytes.fromhex(self.zid.rjust(32, "0"))[:16]
        self._entity_ids = itertools.count(1)
        self.entities: list[Entity] = []  # the graph tokens this link declared
        self.node = Entity(
            style.domain_id, self.zid, 0, 0, NODE, node_name(name), namespace=self._namespace()
        )
        if self.rmw:
            self._declare_token(self.node)

    @property
    def rmw(self) -> bool:
        return self.style.style == "rmw_zenoh"

    def _namespace(self) -> str:
        namespace = self.style.namespace.strip("/")
        return "/" + namespace if namespace else "/"

    def _declare_token(self, entity: Entity) -> None:
        self._handles.append(self.session.liveliness().declare_token(entity.keyexpr))
        self.entities.append(entity)

    def use_distro(self, distro: str) -> None:
        """Build keys and tokens for ``distro`` from now on; only before the first endpoint."""
        if self._publishers or any(e.kind != NODE for e in self.entities):
            raise RuntimeError("the distro is chosen before any endpoint is declared")
        self.style = dataclasses.replace(self.style, distro=distro)

    def endpoint(self, kind: str, topic: str, ros_type: str) -> Entity:
        """This node's publisher or subscriber of ``topic``, as rmw_zenoh names it."""
        namespace = self.style.namespace.strip("/")
        name = ros_name(topic, "topic")
        return Entity(
            self.style.domain_id,
            self.zid,
            0,
            next(self._entity_ids),
            kind,
            self.node.node,
            namespace=self._namespace(),
            topic=f"/{namespace}/{name}" if namespace else f"/{name}",
            ros_type=dds_type_name(ros_type),
            type_hash=type_hash_field(ros_type, self.style.distro),
            qos=SENSOR_QOS if kind == SUBSCRIBER else DEFAULT_QOS,
        )

    def graph(self, timeout_s: float = 1.0) -> RobotGraph:
        """The ROS graph of the domain now, as the robot's liveliness tokens tell (ours left
        out); tokens that do not parse are skipped."""
        entities = []
        replies = self.session.liveliness().get(
            f"{ADMIN_SPACE}/{self.style.domain_id}/**", timeout=timeout_s
        )
        for reply in replies:
            if reply.ok is None:
                continue
            try:
                entities.append(parse_token(str(reply.ok.key_expr)))
            except ValueError:
                continue
        return RobotGraph.of(entities, exclude_zid=self.zid)

    @classmethod
    def open(cls, config: zenoh.Config, style: KeyStyle, name: str) -> ZenohLink:
        try:
            return cls(zenoh.open(config), style, name, connect_endpoints(config))
        except zenoh.ZError as e:
            unreachable = "Unable to connect" in str(e)  # (zenoh's words: a client, no router)
            error = ZenohUnreachableError if unreachable else ZenohLinkError
            raise error(f"cannot open a zenoh session: {e}") from None

    def subscribe(
        self,
        topics: Iterable[tuple[str, str]],
        on_raw: Callable[[RawMessage], None],
        *,
        transient_local: bool = False,
    ) -> None:
        """Every sample on these (topic, ROS type) pairs goes to `on_raw` as received. With
        `transient_local` (latched topics such as /tf_static) the publishers' caches are asked
        for what they sent before, as rmw_zenoh's transient-local subscriptions do."""
        for topic, ros_type in topics:

            def handler(sample: zenoh.Sample, topic: str = topic, ros_type: str = ros_type):
                on_raw(RawMessage(topic, ros_type, _stamp_of(sample), sample.payload.to_bytes()))

            key = subscribe_key(self.style, topic, ros_type)
            self.subscribed[topic] = key
            subscriber: zenoh.Subscriber[None] | zenoh.ext.AdvancedSubscriber[None]
            if transient_local:
                history = zenoh.ext.HistoryConfig(detect_late_publishers=True)
                subscriber = zenoh.ext.declare_advanced_subscriber(
                    self.session, key, handler, history=history
                )
            else:
                subscriber = self.session.declare_subscriber(key, handler)
            self._handles.append(subscriber)
            if self.rmw:
                entity = self.endpoint(SUBSCRIBER, topic, ros_type)
                if transient_local:
                    qos = dataclasses.replace(DEFAULT_QOS, durability=TRANSIENT_LOCAL, depth=1)
                    entity = dataclasses.replace(entity, qos=qos)
                self._declare_token(entity)

    def publish(self, raw: RawMessage) -> None:
        """Send now. Images may be dropped under congestion (a late frame is worthless);
        everything else goes at real-time priority. In the rmw_zenoh style the attachment
        carries, as rmw_zenoh's does, the publish time and the publisher's own GID; in the bridge
        style (zenoh-bridge-ros2dds ignores it) the message's own stamp, so a tracklens peer
        knows which sensor sample a command answers (Twist has no header)."""
        entry = self._publishers.get(raw.topic)
        if entry is None:
            image = raw.ros_type in IMAGE_TYPES
            gid = self._gid
            if self.rmw:
                entity = self.endpoint(PUBLISHER, raw.topic, raw.ros_type)
                self._declare_token(entity)
                gid = entity.gid
            publisher = self.session.declare_publisher(
                topic_key(self.style, raw.topic, raw.ros_type),
                congestion_control=(
                    zenoh.CongestionControl.DROP if image else zenoh.CongestionControl.BLOCK
                ),
                priority=zenoh.Priority.DATA_HIGH if image else zenoh.Priority.REAL_TIME,
                express=True,
            )
            entry = self._publishers[raw.topic] = (publisher, gid)
        publisher, gid = entry
        stamp = time.time_ns() if self.rmw else raw.stamp_ns
        attachment = rmw_attachment(next(self._sequence), stamp, gid)
        publisher.put(raw.data, attachment=attachment)

    def announce(self, role: str) -> None:
        """Say this process is alive as `role` (robot, tracker) for as long as the link is."""
        self._handles.append(
            self.session.liveliness().declare_token(f"{ALIVE_PREFIX}/{role}/{self.name}")
        )

    def watch(self, role: str, on_change: Callable[[str, bool], None]) -> None:
        """`on_change(name, alive)` when a `role` process appears or goes away (its session
        closed or its lease ran out), on zenoh's thread."""

        def handler(sample: zenoh.Sample) -> None:
            name = str(sample.key_expr).rsplit("/", 1)[-1]
            on_change(name, sample.kind == zenoh.SampleKind.PUT)

        self._handles.append(
            self.session.liveliness().declare_subscriber(
                f"{ALIVE_PREFIX}/{role}/*", handler, history=True
            )
        )

    def close(self) -> None:
        for handle in self._handles:
            handle.undeclare()
        self._handles.clear()
        for publisher, _gid in self._publishers.values():
            publisher.undeclare()
        self._publishers.clear()
        self.session.close()
