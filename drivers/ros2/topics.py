"""Which tracklens message travels on which named ROS topic, and the codec that maps both ways.

Images: with ``compressed`` (the default) a camera publishes a CompressedImage (JPEG) on
``<topic>/compressed``; without, an Image bgr8 on ``<topic>``. Decoding accepts both topics.
Pan/tilt: one PanTiltCommand (or PanTiltState) is one JointState message naming that camera's two
joints, ``<camera>_pan`` and ``<camera>_tilt``; a received JointState may name several cameras and
decodes to one message per camera.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from tracklens.drivers.messages import (
    CameraFrame,
    LaserScan,
    Odometry,
    PanTiltCommand,
    PanTiltState,
    VelocityCommand,
)

from . import codec
from .camera_info import CAMERA_INFO, TF_MESSAGE
from .codec import DecodeError
from .image_limits import ImageLimits
from .keys import ros_name
from .types import (
    COMPRESSED_IMAGE,
    IMAGE,
    JOINT_STATE,
    LASER_SCAN,
    ODOMETRY,
    TWIST,
    normalize_type,
)

COMPRESSED_SUFFIX = "compressed"
CAMERA_IDS = ("ball", "left", "right")  # camera_id -> TopicNames field: ball -> camera


@dataclass(frozen=True)
class TopicNames:
    """ROS topic names (relative: no leading ``/``), with ROS's usual defaults."""

    camera: str = "camera/image_raw"  # the ball camera, camera_id "ball"
    left: str = "left/image_raw"
    right: str = "right/image_raw"
    odom: str = "odom"
    scan: str = "scan"
    cmd_vel: str = "cmd_vel"
    joint_states: str = "pan_tilt/joint_states"
    pan_tilt_command: str = "pan_tilt/command"
    compressed: bool = True
    camera_info: str = ""  # the ball camera's; "" -> beside its image: camera/camera_info
    tf_static: str = "tf_static"

    def __post_init__(self) -> None:
        if not self.camera_info:
            parent = self.camera.strip("/").rpartition("/")[0]
            info = f"{parent}/camera_info" if parent else "camera_info"
            object.__setattr__(self, "camera_info", info)
        seen: dict[str, str] = {}
        for field in dataclasses.fields(self):
            if field.name == "compressed":
                continue
            name = ros_name(getattr(self, field.name), f"topic {field.name}")
            object.__setattr__(self, field.name, name)
            names = [name]
            if field.name in ("camera", "left", "right"):
                names.append(f"{name}/{COMPRESSED_SUFFIX}")
            for topic in names:
                if topic in seen:
                    raise ValueError(f"topics {seen[topic]} and {field.name} are both {topic!r}")
                seen[topic] = field.name

    def camera_topic(self, camera_id: str) -> str:
        """The base (raw Image) topic of a camera."""
        if camera_id not in CAMERA_IDS:
            raise ValueError(
                f"no topic for camera {camera_id!r} (cameras: {', '.join(CAMERA_IDS)})"
            )
        return self.camera if camera_id == "ball" else getattr(self, camera_id)

    def image_topic(self, camera_id: str) -> tuple[str, str]:
        """(topic, ROS type) a camera publishes on, as ``compressed`` says."""
        base = self.camera_topic(camera_id)
        if self.compressed:
            return f"{base}/{COMPRESSED_SUFFIX}", COMPRESSED_IMAGE
        return base, IMAGE


def topic_names_from_mapping(d: dict[str, Any]) -> TopicNames:
    """TopicNames from a TOML table such as ``[ros2.topics]``; ValueError names a key that is
    unknown or of the wrong type."""
    fields = {f.name for f in dataclasses.fields(TopicNames)}
    unknown = sorted(set(d) - fields)
    if unknown:
        raise ValueError(
            f"unknown topic key(s) {', '.join(unknown)} (known: {', '.join(sorted(fields))})"
        )
    for key, value in d.items():
        wanted = bool if key == "compressed" else str
        if not isinstance(value, wanted):
            raise ValueError(f"topic key {key} must be a {wanted.__name__}, got {value!r}")
    return TopicNames(**d)


@dataclass(frozen=True)
class RawMessage:
    """One serialized message on one topic: the unit of transport and of recording.
    ``stamp_ns`` is the message's own stamp, or the receive/log time when it has none."""

    topic: str
    ros_type: str
    stamp_ns: int
    data: bytes


DEFAULT_TOPICS = TopicNames()
Decoded = CameraFrame | Odometry | LaserScan | VelocityCommand | PanTiltCommand | PanTiltState
_Decoder = Callable[[RawMessage], list[Decoded]]


class Ros2Codec:
    """tracklens messages <-> RawMessages on the topics of ``topics``."""

    def __init__(
        self,
        topics: TopicNames = DEFAULT_TOPICS,
        *,
        jpeg_quality: int = 90,
        image_limits: Mapping[str, ImageLimits] | None = None,
    ) -> None:
        """`image_limits`: per camera id, the largest image decoded (the hard limits else). It
        is read at each decode, so a caller that learns the camera later (its camera_info) may
        update the mapping it passed."""
        self.topics = topics
        self.jpeg_quality = jpeg_quality
        limits: Mapping[str, ImageLimits] = {} if image_limits is None else image_limits
        self._routes: dict[str, tuple[str, _Decoder]] = {
            topics.odom: (ODOMETRY, lambda r: [codec.decode_odometry(r.data)]),
            topics.scan: (LASER_SCAN, lambda r: [codec.decode_laser_scan(r.data)]),
            topics.cmd_vel: (TWIST, lambda r: [codec.decode_twist(r.data, r.stamp_ns)]),
            topics.joint_states: (
                JOINT_STATE,
                lambda r: [*codec.decode_pan_tilt_states(r.data)],
            ),
            topics.pan_tilt_command: (
                JOINT_STATE,
                lambda r: [*codec.decode_pan_tilt_commands(r.data)],
            ),
            # camera geometry: read before the run (app.sources.robot_camera), nothing for the loop
            topics.camera_info: (CAMERA_INFO, lambda r: []),
            topics.tf_static: (TF_MESSAGE, lambda r: []),
        }
        for camera_id in CAMERA_IDS:
            base = topics.camera_topic(camera_id)
            self._routes[base] = (IMAGE, _image_decoder(IMAGE, camera_id, limits))
            self._routes[f"{base}/{COMPRESSED_SUFFIX}"] = (
                COMPRESSED_IMAGE,
                _image_decoder(COMPRESSED_IMAGE, camera_id, limits),
            )

    def encode(self, message: object) -> list[RawMessage]:
        """The RawMessage(s) that carry ``message``; TypeError for a type with no topic."""
        t = self.topics
        match message:
            case CameraFrame():
                topic, ros_type = t.image_topic(message.camera_id)
                data = codec.encode_image(
                    message,
                    compressed=t.compressed,
                    frame_id=f"{message.camera_id}_camera",
                    jpeg_quality=self.jpeg_quality,
                )
                return [RawMessage(topic, ros_type, message.stamp_ns, data)]
            case Odometry():
                data = codec.encode_odometry(message)
                return [RawMessage(t.odom, ODOMETRY, message.stamp_ns, data)]
            case LaserScan():
                data = codec.encode_laser_scan(message)
                return [RawMessage(t.scan, LASER_SCAN, message.stamp_ns, data)]
            case VelocityCommand():
                data = codec.encode_twist(message)
                return [RawMessage(t.cmd_vel, TWIST, message.stamp_ns, data)]
            case PanTiltCommand():
                data = codec.encode_pan_tilt_commands(message.stamp_ns, [message])
                return [RawMessage(t.pan_tilt_command, JOINT_STATE, message.stamp_ns, data)]
            case PanTiltState():
                data = codec.encode_pan_tilt_states(message.stamp_ns, [message])
                return [RawMessage(t.joint_states, JOINT_STATE, message.stamp_ns, data)]
        raise TypeError(f"no ROS topic for a {type(message).__name__}")

    def knows(self, topic: str) -> bool:
        """True if ``topic`` is one this codec decodes."""
        return topic.strip("/") in self._routes

    def decode(self, raw: RawMessage) -> list[Decoded]:
        """The tracklens messages in ``raw``; [] for a topic this codec does not know."""
        route = self._routes.get(raw.topic.strip("/"))
        if route is None:
            return []
        expected, decoder = route
        if normalize_type(raw.ros_type) != expected:
            raise DecodeError(f"topic {raw.topic!r} carries {expected}, got a {raw.ros_type}")
        try:
            return decoder(raw)
        except DecodeError as exc:
            raise DecodeError(f"topic {raw.topic!r}: {exc}") from exc

    def subscriptions(self, cameras: Iterable[str] = CAMERA_IDS) -> list[tuple[str, str]]:
        """(topic, ROS type) a tracklens run listens to: `cameras` (camera_ids), odometry, laser,
        pan/tilt."""
        t = self.topics
        images = [t.image_topic(camera_id) for camera_id in cameras]
        return [*images, (t.odom, ODOMETRY), (t.scan, LASER_SCAN), (t.joint_states, JOINT_STATE)]

    def publications(self) -> list[tuple[str, str]]:
        """(topic, ROS type) a tracklens run publishes: velocity and pan/tilt commands."""
        return [(self.topics.cmd_vel, TWIST), (self.topics.pan_tilt_command, JOINT_STATE)]


def _image_decoder(ros_type: str, camera_id: str, limits: Mapping[str, ImageLimits]) -> _Decoder:
    unlimited = ImageLimits()  # the hard limits
    return lambda raw: [
        codec.decode_image(raw.data, ros_type, camera_id, limits.get(camera_id, unlimited))
    ]
