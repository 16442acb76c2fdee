"""rmw_zenoh's ROS graph: the liveliness tokens that make a node, a publisher or a subscriber
visible to ``ros2 node list`` / ``ros2 topic info``, their GIDs, and reading a robot's tokens.
Pure strings: no zenoh import.

Built as ros2/rmw_zenoh builds them (``rmw_zenoh_cpp/src/detail/liveliness_utils.cpp``,
``Entity::Entity`` and ``qos_to_keyexpr``; ``qos.cpp`` for the defaults a QoS string omits)::

    @ros2_lv/<domain>/<zid>/<nid>/<eid>/<NN|MP|MS|SS|SC>/<enclave>/<namespace>/<node>
             [/<topic>/<DDS type>/<type hash>/<qos>]

every name mangled (``/`` -> ``%``). The GID is XXH3-128 of the whole token, its low 64 bits then
its high 64 bits, little endian (``Entity::Entity``, ``simplified_XXH3_128bits``). Humble's
rmw_zenoh writes the literal ``TypeHashNotSupported`` where Jazzy writes the RIHS01 hash, in the
token and in the data key alike.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import xxhash

from .types import type_hash

ADMIN_SPACE = "@ros2_lv"
NODE, PUBLISHER, SUBSCRIBER = "NN", "MP", "MS"
KINDS = (NODE, PUBLISHER, SUBSCRIBER, "SS", "SC")
DISTROS = ("humble", "jazzy")
HUMBLE_HASH = "TypeHashNotSupported"

# rmw_qos_*_policy_e values (rmw/types.h) and rmw_zenoh's defaults, which a QoS string leaves out.
RELIABLE, BEST_EFFORT = 1, 2
TRANSIENT_LOCAL, VOLATILE = 1, 2
KEEP_LAST = 1
_DEFAULT_RELIABILITY, _DEFAULT_DURABILITY, _DEFAULT_HISTORY, _DEFAULT_DEPTH = 1, 2, 1, 42


def type_hash_field(ros_type: str, distro: str) -> str:
    """The type-hash part of a key or token: RIHS01 on Jazzy, ``TypeHashNotSupported`` on
    Humble."""
    if distro not in DISTROS:
        raise ValueError(f"ROS distro {distro!r} is not one of {', '.join(DISTROS)}")
    return HUMBLE_HASH if distro == "humble" else type_hash(ros_type)


def mangle(name: str) -> str:
    return name.replace("/", "%")


def demangle(name: str) -> str:
    return name.replace("%", "/")


@dataclass(frozen=True)
class Qos:
    """The QoS an endpoint declares (the parts tracklens sets; the rest stay rmw_zenoh's
    defaults: infinite deadline, lifespan and lease, automatic liveliness)."""

    reliability: int = RELIABLE
    durability: int = VOLATILE
    history: int = KEEP_LAST
    depth: int = 10

    def keyexpr(self) -> str:
        """``qos_to_keyexpr``: each field, left empty where it is rmw_zenoh's default."""

        def part(value: int, default: int) -> str:
            return "" if value == default else str(value)

        return (
            f"{part(self.reliability, _DEFAULT_RELIABILITY)}:"
            f"{part(self.durability, _DEFAULT_DURABILITY)}:"
            f"{part(self.history, _DEFAULT_HISTORY)},{part(self.depth, _DEFAULT_DEPTH)}:,:,:,,"
        )

    @classmethod
    def parse(cls, text: str) -> Qos:
        parts = text.split(":")
        if len(parts) < 6 or "," not in parts[2]:
            raise ValueError(f"QoS {text!r} is not <rel>:<dur>:<hist>,<depth>:...")
        history, depth = parts[2].split(",")[:2]
        try:
            return cls(
                int(parts[0] or _DEFAULT_RELIABILITY),
                int(parts[1] or _DEFAULT_DURABILITY),
                int(history or _DEFAULT_HISTORY),
                int(depth or _DEFAULT_DEPTH),
            )
        except ValueError:
            raise ValueError(f"QoS {text!r} has a field that is not a number") from None


SENSOR_QOS = Qos(reliability=BEST_EFFORT, depth=5)  # rmw_qos_profile_sensor_data
DEFAULT_QOS = Qos()  # rmw_qos_profile_default: reliable, volatile, keep last 10


@dataclass(frozen=True)
class Entity:
    """One node or endpoint of the ROS graph, as its liveliness token says. ``namespace`` and
    ``enclave`` are absolute (``/`` for none); ``topic`` is fully qualified (``/cmd_vel``);
    ``ros_type`` is the DDS name (``geometry_msgs::msg::dds_::Twist_``)."""

    domain_id: int
    zid: str
    nid: int
    eid: int
    kind: str
    node: str
    namespace: str = "/"
    enclave: str = "/"
    topic: str = ""
    ros_type: str = ""
    type_hash: str = ""
    qos: Qos | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"entity kind {self.kind!r} is not one of {', '.join(KINDS)}")
        if self.kind != NODE and not (self.topic and self.ros_type and self.type_hash):
            raise ValueError(f"a {self.kind} entity needs a topic, a type and a type hash")

    @property
    def keyexpr(self) -> str:
        """The liveliness token's key."""
        parts = [
            ADMIN_SPACE,
            str(self.domain_id),
            self.zid,
            str(self.nid),
            str(self.eid),
            self.kind,
            mangle(self.enclave),
            mangle(self.namespace),
            mangle(self.node),
        ]
        if self.kind != NODE:
            qos = (self.qos or DEFAULT_QOS).keyexpr()
            parts += [mangle(self.topic), mangle(self.ros_type), mangle(self.type_hash), qos]
        return "/".join(parts)

    @property
    def gid(self) -> bytes:
        """rmw_zenoh's 16-byte GID: XXH3-128 of the token, low then high 64 bits, little
        endian."""
        return xxhash.xxh3_128_intdigest(self.keyexpr.encode()).to_bytes(16, "little")

    @property
    def node_fqn(self) -> str:
        return f"{self.namespace.rstrip('/')}/{self.node}"

    @property
    def distro(self) -> str | None:
        """Which distro wrote this token, from its type-hash field (None for a node)."""
        if self.kind == NODE:
            return None
        return "humble" if self.type_hash == HUMBLE_HASH else "jazzy"


def parse_token(key: str) -> Entity:
    """The Entity a liveliness token names; ValueError naming what is wrong."""
    parts = key.split("/")
    if len(parts) < 9 or parts[0] != ADMIN_SPACE or any(not p for p in parts):
        raise ValueError(f"{key!r} is not an rmw_zenoh liveliness token")
    try:
        domain_id, nid, eid = int(parts[1]), int(parts[3]), int(parts[4])
    except ValueError:
        raise ValueError(f"{key!r}: domain, node and entity ids must be numbers") from None
    kind = parts[5]
    topic = ros_type = type_hash = ""  # a node's token names no endpoint
    qos: Qos | None = None
    if kind != NODE:
        if len(parts) < 13:
            raise ValueError(f"{key!r}: a {kind} token needs topic, type, hash and QoS")
        topic, ros_type, type_hash = demangle(parts[9]), demangle(parts[10]), demangle(parts[11])
        qos = Qos.parse(parts[12])
    return Entity(
        domain_id=domain_id,
        zid=parts[2],
        nid=nid,
        eid=eid,
        kind=kind,
        enclave=demangle(parts[6]),
        namespace=demangle(parts[7]),
        node=demangle(parts[8]),
        topic=topic,
        ros_type=ros_type,
        type_hash=type_hash,
        qos=qos,
    )


@dataclass(frozen=True)
class RobotGraph:
    """What a robot's tokens tell: its nodes, who publishes and subscribes what."""

    entities: tuple[Entity, ...] = ()

    @classmethod
    def of(cls, entities: Iterable[Entity], *, exclude_zid: str = "") -> RobotGraph:
        """The graph of ``entities``, without those of the session ``exclude_zid`` (our own)."""
        return cls(tuple(e for e in entities if e.zid != exclude_zid))

    def nodes(self) -> list[str]:
        return sorted({e.node_fqn for e in self.entities if e.kind == NODE})

    def publishers(self, topic: str) -> list[Entity]:
        fq = "/" + topic.strip("/")
        return [e for e in self.entities if e.kind == PUBLISHER and e.topic == fq]

    def missing_publishers(self, topics: Iterable[str]) -> list[str]:
        """The topics (as given) that no entity of the graph publishes."""
        return [t for t in topics if not self.publishers(t)]

    def distro(self) -> str | None:
        """The distro the robot's endpoints were built for; None when they say nothing (no
        endpoints) or disagree."""
        seen = {e.distro for e in self.entities if e.distro is not None}
        return seen.pop() if len(seen) == 1 else None
