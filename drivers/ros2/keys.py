"""Zenoh key expressions for ROS 2 topics, and rmw_zenoh's per-sample attachment. Pure strings and
bytes: no zenoh import.

Two styles (DESIGN.md, "Zenoh and ROS 2"):

- ``bridge``: zenoh-bridge-ros2dds maps the ROS topic ``/ns/topic`` to the key ``ns/topic`` (the
  name without its leading ``/``; the bridge's ``namespace`` setting is a prefix). No attachment.
- ``rmw_zenoh``: ``<domain_id>/<fully qualified name without its leading and trailing />/<DDS type
  name>/<RIHS01 type hash>``, for example
  ``0/chatter/std_msgs::msg::dds_::String_/RIHS01_df668c74...``. Built as rmw_zenoh builds it in
  ros2/rmw_zenoh ``rmw_zenoh_cpp/src/detail/liveliness_utils.cpp`` (``TopicInfo::TopicInfo``:
  ``topic_keyexpr_ = domain_id + "/" + strip_slashes(name) + "/" + type + "/" + type_hash``), the
  type name as in ``rmw_zenoh_cpp/src/detail/type_support_common.hpp`` (``_create_type_name``:
  ``<namespace>::dds_::<Name>_``) on jazzy, kilted and rolling; on humble the hash is the
  literal ``TypeHashNotSupported`` (``graph.type_hash_field``).
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass

from .codec import DecodeError
from .graph import DISTROS, type_hash_field

STYLES = ("bridge", "rmw_zenoh")

# A ROS 2 name: tokens of letters, digits and _ (not starting with a digit), single slashes.
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*")
_TYPE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)/(msg|srv|action)/([A-Za-z_][A-Za-z0-9_]*)")

# rmw_zenoh's attachment (rmw_zenoh_cpp/src/detail/attachment_helpers.cpp, AttachmentData::
# serialize_to_zbytes): zenoh-ext serialization of int64 sequence_number, int64 source_timestamp
# and std::array<uint8_t, RMW_GID_STORAGE_SIZE = 16> source_gid: two little-endian int64, then
# the array as a sequence: its length as a LEB128 varint (16 -> one byte 0x10) and 16 bytes.
GID_SIZE = 16
ATTACHMENT_SIZE = 8 + 8 + 1 + GID_SIZE  # 33
_ATTACHMENT = struct.Struct(f"<qqB{GID_SIZE}s")


def ros_name(name: str, what: str = "name") -> str:
    """``name`` without leading and trailing slashes; ValueError if it is not a ROS 2 name."""
    stripped = name.strip("/")
    if not _NAME.fullmatch(stripped):
        raise ValueError(
            f"{what} {name!r} is not a ROS 2 name: tokens of letters, digits and _ "
            "(not starting with a digit) separated by single /"
        )
    return stripped


@dataclass(frozen=True)
class KeyStyle:
    """How ROS topics map to zenoh keys: ``style`` "bridge" (zenoh-bridge-ros2dds) or
    "rmw_zenoh"; ``namespace`` prefixes every topic; ``domain_id`` is rmw_zenoh's ROS_DOMAIN_ID;
    ``distro`` ("jazzy" or "humble") decides rmw_zenoh's type-hash field."""

    style: str = "bridge"
    namespace: str = ""
    domain_id: int = 0
    distro: str = "jazzy"

    def __post_init__(self) -> None:
        if self.style not in STYLES:
            raise ValueError(f"key style {self.style!r} is not one of {', '.join(STYLES)}")
        if self.namespace.strip("/"):
            ros_name(self.namespace, "namespace")
        if isinstance(self.domain_id, bool) or not isinstance(self.domain_id, int):
            raise ValueError(f"domain_id must be an integer, got {self.domain_id!r}")
        if self.domain_id < 0:
            raise ValueError(f"domain_id must be >= 0, got {self.domain_id}")
        if self.distro not in DISTROS:
            raise ValueError(f"distro {self.distro!r} is not one of {', '.join(DISTROS)}")


def topic_path(style: KeyStyle, topic: str) -> str:
    """`topic` under the style's namespace, without slashes at its ends (`bot1/odom`)."""
    name = ros_name(topic, "topic")
    namespace = style.namespace.strip("/")
    return f"{namespace}/{name}" if namespace else name


def dds_type_name(ros_type: str) -> str:
    """``sensor_msgs/msg/Image`` -> ``sensor_msgs::msg::dds_::Image_``."""
    match = _TYPE.fullmatch(ros_type)
    if not match:
        raise ValueError(f"ROS type {ros_type!r} is not of the form pkg/msg/Name")
    package, kind, name = match.groups()
    return f"{package}::{kind}::dds_::{name}_"


def topic_key(style: KeyStyle, topic: str, ros_type: str) -> str:
    """The key a publisher of ``topic`` (type ``ros_type``) puts samples on."""
    path = topic_path(style, topic)
    if style.style == "bridge":
        return path
    hash_field = type_hash_field(ros_type, style.distro)
    return f"{style.domain_id}/{path}/{dds_type_name(ros_type)}/{hash_field}"


def subscribe_key(style: KeyStyle, topic: str, ros_type: str) -> str:
    """The key expression to subscribe to ``topic``; for rmw_zenoh any type hash (``*``) matches,
    so a publisher built against another version of the message still reaches us."""
    path = topic_path(style, topic)
    if style.style == "bridge":
        return path
    return f"{style.domain_id}/{path}/{dds_type_name(ros_type)}/*"


@dataclass(frozen=True)
class RmwAttachment:
    """What rmw_zenoh attaches to every sample."""

    sequence_number: int
    source_timestamp_ns: int
    gid: bytes


def rmw_attachment(sequence_number: int, source_timestamp_ns: int, gid: bytes) -> bytes:
    """The 33-byte attachment rmw_zenoh sends with a sample (see ``_ATTACHMENT``)."""
    if len(gid) != GID_SIZE:
        raise ValueError(f"gid must be {GID_SIZE} bytes, got {len(gid)}")
    try:
        return _ATTACHMENT.pack(sequence_number, source_timestamp_ns, GID_SIZE, bytes(gid))
    except struct.error as exc:
        raise ValueError(f"sequence number or timestamp out of int64 range: {exc}") from exc


def parse_rmw_attachment(data: bytes) -> RmwAttachment:
    """The fields of an rmw_zenoh attachment; anything but the exact layout is a DecodeError."""
    if len(data) != ATTACHMENT_SIZE:
        raise DecodeError(f"rmw_zenoh attachment is {len(data)} bytes, {ATTACHMENT_SIZE} expected")
    sequence_number, timestamp, gid_len, gid = _ATTACHMENT.unpack(bytes(data))
    if gid_len != GID_SIZE:
        raise DecodeError(f"rmw_zenoh attachment gid length is {gid_len}, {GID_SIZE} expected")
    return RmwAttachment(sequence_number, timestamp, gid)
