"""Samples for the ROS 2 codec tests: a stamp, a smooth image, a header, CDR both ways."""

from __future__ import annotations

import cv2
import numpy as np
from tracklens.drivers.ros2.types import COMPRESSED_IMAGE, TYPESTORE

STAMP = 1_700_000_000_123_456_789
T = TYPESTORE.types


def rosbags_decode(data: bytes, ros_type: str):
    return TYPESTORE.deserialize_cdr(data, ros_type)


def sample_image(seed: int = 0, shape=(48, 64, 3)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur(rng.integers(0, 256, shape, dtype=np.uint8), (21, 21), 0)


def header(stamp_ns: int = STAMP, frame_id: str = ""):
    sec, nanosec = divmod(stamp_ns, 10**9)
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame_id
    )


def cdr(message, ros_type: str) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(message, ros_type))


def compressed(data: bytes, fmt: str = "jpeg") -> bytes:
    msg = T[COMPRESSED_IMAGE](header=header(), format=fmt, data=np.frombuffer(data, np.uint8))
    return cdr(msg, COMPRESSED_IMAGE)
