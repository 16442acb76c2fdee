"""Fault injection for the simulator and replay sources: a schedule of faults on a message stream.

`FaultInjector` works on both layers a source has: decoded messages (the simulator's, a
replay's) and RawMessages (the bytes a robot sends or a recording holds). Each `Fault` names a
kind, a stream and a time in seconds after the stream's first stamp; with a `duration_s` it
applies to every message of that stream in the window, without one to the first message at or
after `at_s`. `applied` counts what was done, so a test or the soak can compare it with what the
run's health summary counted.

Message faults (stream as `app.sources.checks.check_stream` names it, e.g. "frame/ball", "Odometry",
"LaserScan", "pan_tilt/left"; for camera_fails the camera id):
    drop          the message is not delivered (a stream that stops for a while)
    nan           odometry x and omega, or a pan/tilt angle, become NaN
    backwards     the stamp goes 100 ms back from the stream's previous one
    repeat        the stamp repeats the stream's previous one
    resize        the image is half its size
    grey          the image loses its colour channels (a wrong encoding)
    no_returns    every range of the scan is inf
    short_scan    the scan loses its last 10 ranges
    camera_fails  a pan/tilt camera reports ok=False and sends no frames
    burst         a frame comes as 4 frames 2 ms apart (images faster than a pipeline takes them)
    future        the stamp is in December 2037 (hostile: a clock far ahead)
Raw faults (stream: the topic):
    corrupt_jpeg  the CompressedImage's JPEG is cut in half (a valid CDR message)
    truncate      the CDR payload is cut in half
    empty         the payload is empty
    wrong_type    the message claims another ROS type
    bomb          the CompressedImage's JPEG header claims 20000x20000 pixels (hostile)
"""

from __future__ import annotations

import dataclasses
import math
import struct
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from tracklens.app.sources.checks import check_stream
from tracklens.drivers.messages import (
    SENSOR_MESSAGES,
    CameraFrame,
    LaserScan,
    Odometry,
    PanTiltState,
)
from tracklens.drivers.ros2.topics import RawMessage
from tracklens.drivers.ros2.types import COMPRESSED_IMAGE, TYPESTORE

MESSAGE_FAULTS = (
    "drop",
    "nan",
    "backwards",
    "repeat",
    "resize",
    "grey",
    "no_returns",
    "short_scan",
    "camera_fails",
    "burst",
    "future",
)
RAW_FAULTS = ("corrupt_jpeg", "truncate", "empty", "wrong_type", "bomb")
FUTURE_NS = 2_145_000_000 * 1_000_000_000  # a stamp in December 2037 (ROS's int32 seconds)
CLOCK_JUMP_NS = 3600 * 1_000_000_000  # a stamp this far ahead is hostile: not the schedule's
BOMB_SIDE = 20000  # the decompression bomb's claimed width and height
BACKWARDS_NS = 100_000_000
BURST = 4
BURST_STEP_NS = 2_000_000
WRONG_TYPE = "std_msgs/msg/String"


@dataclass(frozen=True)
class Fault:
    kind: str
    stream: str
    at_s: float
    duration_s: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in MESSAGE_FAULTS + RAW_FAULTS:
            known = ", ".join(MESSAGE_FAULTS + RAW_FAULTS)
            raise ValueError(f"unknown fault kind {self.kind!r} (known: {known})")
        if self.at_s < 0 or self.duration_s < 0:
            raise ValueError(f"fault {self.kind} on {self.stream}: times must be >= 0")

    def is_raw(self) -> bool:
        return self.kind in RAW_FAULTS


def repeated(faults: Iterable[Fault], every_s: float, until_s: float) -> list[Fault]:
    """The faults again every `every_s` seconds while they start before `until_s`."""
    out = []
    for fault in faults:
        k = 0
        while fault.at_s + k * every_s < until_s:
            out.append(dataclasses.replace(fault, at_s=fault.at_s + k * every_s))
            k += 1
    return sorted(out, key=lambda f: f.at_s)


class FaultInjector:
    """Applies a schedule of faults to messages or RawMessages, one at a time, in stream order."""

    def __init__(self, faults: Iterable[Fault]) -> None:
        self.faults = sorted(faults, key=lambda f: f.at_s)
        self.applied: Counter[str] = Counter()
        self._start_ns: int | None = None
        self._clock_ns = 0  # the newest plausible stamp: the schedule's clock
        self._done: set[int] = set()  # one-shot faults already applied
        self._first = 0  # faults before this one are over
        self._last: dict[str, int] = {}  # stream -> the last stamp delivered

    def stream(self, messages: Iterable[Any]) -> Iterator[Any]:
        """`messages` with the faults applied."""
        for message in messages:
            yield from self.apply(message)

    def apply(self, message: Any) -> list[Any]:
        """What becomes of one message: itself, changed, several, or nothing."""
        if isinstance(message, RawMessage):
            key, raw = message.topic, True
        elif isinstance(message, SENSOR_MESSAGES):
            key, raw = check_stream(message), False
        else:
            return [message]
        if self._start_ns is None:
            self._start_ns = self._clock_ns = message.stamp_ns
        if message.stamp_ns - self._clock_ns < CLOCK_JUMP_NS:  # a hostile stamp moves nothing
            self._clock_ns = max(self._clock_ns, message.stamp_ns)
        t_s = (self._clock_ns - self._start_ns) / 1e9
        out = [message]
        while self._first < len(self.faults) and self._over(self._first, t_s):
            self._first += 1
        for i in range(self._first, len(self.faults)):
            fault = self.faults[i]
            if fault.at_s > t_s:
                break
            if fault.is_raw() != raw or not self._matches(fault, key, message):
                continue
            if fault.duration_s > 0:
                if t_s >= fault.at_s + fault.duration_s:
                    continue
            elif i in self._done:
                continue
            else:
                self._done.add(i)
            self.applied[fault.kind] += 1
            out = [changed for m in out for changed in self._change(fault, m, key)]
        for m in out:
            if m.stamp_ns - self._clock_ns < CLOCK_JUMP_NS:
                self._last[key] = m.stamp_ns
        return out

    def _over(self, i: int, t_s: float) -> bool:
        fault = self.faults[i]
        if fault.duration_s > 0:
            return t_s >= fault.at_s + fault.duration_s
        return i in self._done

    @staticmethod
    def _matches(fault: Fault, key: str, message: Any) -> bool:
        if fault.kind == "camera_fails":
            return getattr(message, "camera_id", None) == fault.stream
        return fault.stream.strip("/") == key.strip("/")  # a recording's /odom is odom

    def _change(self, fault: Fault, m: Any, key: str) -> list[Any]:
        kind = fault.kind
        last = self._last.get(key)
        if kind == "drop":
            return []
        if kind == "camera_fails":
            if isinstance(m, PanTiltState):
                return [dataclasses.replace(m, pan=math.nan, tilt=math.nan, ok=False)]
            return [] if isinstance(m, CameraFrame) else [m]
        if kind in ("backwards", "repeat"):
            if last is None:
                return [m]
            stamp = last - BACKWARDS_NS if kind == "backwards" else last
            return [dataclasses.replace(m, stamp_ns=stamp)]
        if kind == "nan":
            return [_with_nan(m)]
        if kind == "future":
            return [dataclasses.replace(m, stamp_ns=FUTURE_NS)]
        if kind in ("resize", "grey", "burst"):
            return _image_fault(kind, _expect(m, CameraFrame, kind))
        if kind in ("no_returns", "short_scan"):
            scan = _expect(m, LaserScan, kind)
            ranges = (
                np.full(len(scan.ranges), np.inf) if kind == "no_returns" else scan.ranges[:-10]
            )
            return [dataclasses.replace(scan, ranges=ranges)]
        return [_raw_fault(kind, m)]


def _expect(message: Any, cls: type, kind: str) -> Any:
    if not isinstance(message, cls):
        raise TypeError(f"fault {kind} applies to a {cls.__name__}, not a {type(message).__name__}")
    return message


def _with_nan(m: Any) -> Any:
    if isinstance(m, Odometry):
        return dataclasses.replace(m, x=math.nan, omega=math.inf)
    if isinstance(m, PanTiltState):
        return dataclasses.replace(m, pan=math.nan)
    if isinstance(m, LaserScan):
        return dataclasses.replace(m, ranges=np.full(len(m.ranges), np.nan))
    raise TypeError(f"fault nan applies to odometry, pan/tilt or a scan, not a {type(m).__name__}")


def _image_fault(kind: str, frame: CameraFrame) -> list[CameraFrame]:
    if kind == "resize":
        return [dataclasses.replace(frame, image=np.ascontiguousarray(frame.image[::2, ::2]))]
    if kind == "grey":
        return [dataclasses.replace(frame, image=np.ascontiguousarray(frame.image[:, :, 1]))]
    return [
        dataclasses.replace(frame, stamp_ns=frame.stamp_ns + k * BURST_STEP_NS)
        for k in range(BURST)
    ]


def _bomb(jpeg: bytes) -> bytes:
    """The JPEG with its frame header (SOF0) claiming BOMB_SIDE x BOMB_SIDE pixels."""
    data = bytearray(jpeg)
    sof = data.find(b"\xff\xc0")
    if sof < 0:
        raise ValueError("fault bomb needs a baseline JPEG (an SOF0 marker)")
    data[sof + 5 : sof + 9] = struct.pack(">HH", BOMB_SIDE, BOMB_SIDE)
    return bytes(data)


def _raw_fault(kind: str, raw: RawMessage) -> RawMessage:
    if kind == "empty":
        return dataclasses.replace(raw, data=b"")
    if kind == "truncate":
        return dataclasses.replace(raw, data=raw.data[: len(raw.data) // 2])
    if kind == "wrong_type":
        return dataclasses.replace(raw, ros_type=WRONG_TYPE)
    if raw.ros_type != COMPRESSED_IMAGE:
        raise TypeError(f"fault {kind} applies to a {COMPRESSED_IMAGE}, not {raw.ros_type}")
    try:
        msg = TYPESTORE.deserialize_cdr(raw.data, COMPRESSED_IMAGE)
    except Exception:  # broken already (another fault cut it): left as it is
        return raw
    data = _bomb(bytes(msg.data)) if kind == "bomb" else msg.data[: len(msg.data) // 2]
    cut = dataclasses.replace(msg, data=np.frombuffer(data, np.uint8))
    return dataclasses.replace(raw, data=bytes(TYPESTORE.serialize_cdr(cut, COMPRESSED_IMAGE)))
