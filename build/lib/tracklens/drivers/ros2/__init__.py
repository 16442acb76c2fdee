"""ROS 2 interop as pure bytes: CDR codecs (rosbags), topic names, zenoh key styles and the
rmw_zenoh attachment. No zenoh import here: the transport builds on this."""

from .codec import DecodeError
from .image_limits import ImageLimits
from .keys import (
    KeyStyle,
    RmwAttachment,
    parse_rmw_attachment,
    rmw_attachment,
    subscribe_key,
    topic_key,
)
from .topics import RawMessage, Ros2Codec, TopicNames, topic_names_from_mapping
from .types import msgdef, type_hash

__all__ = [
    "DecodeError",
    "ImageLimits",
    "KeyStyle",
    "RawMessage",
    "RmwAttachment",
    "Ros2Codec",
    "TopicNames",
    "msgdef",
    "parse_rmw_attachment",
    "rmw_attachment",
    "subscribe_key",
    "topic_key",
    "topic_names_from_mapping",
    "type_hash",
]
