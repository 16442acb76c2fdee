"""tracklens messages <-> ROS 2 CDR bytes, through the rosbags typestore.

Every ``decode_*`` takes untrusted bytes and raises only :class:`DecodeError`, whose message names
the ROS type and what is wrong. Stamps: ``stamp_ns`` <-> ``builtin_interfaces/Time`` (sec, nanosec).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np
from tracklens.drivers.messages import (
    CameraFrame,
    LaserScan,
    Odometry,
    PanTiltCommand,
    PanTiltState,
    VelocityCommand,
)

from .image_limits import ImageHeaderError, ImageLimits, compressed_size
from .types import COMPRESSED_IMAGE, IMAGE, JOINT_STATE, LASER_SCAN, ODOMETRY, TWIST, TYPESTORE

_NS = 1_000_000_000
_INT32 = 2**31
MAX_JOINT_STATE_BYTES = 64 * 1024  # a robot's joint_states, names and all: a few KB
# A laser's ranges at most (a 2-D scanner gives 360-3600): a scan of 10 million held the loop
# 2.3 s and took 811 MiB; the bytes bound it before it is deserialised (ranges and intensities).
MAX_SCAN_RANGES = 16_384
MAX_SCAN_BYTES = 8 * MAX_SCAN_RANGES + 4096
# Scans in one JPEG at most (a progressive one from OpenCV or Pillow has 10): 20,000 empty scans
# in 262 kB held the decode thread, which every topic shares, 0.5-1.6 s.
MAX_JPEG_SCANS = 64
_T = TYPESTORE.types
_Time = _T["builtin_interfaces/msg/Time"]
_Header = _T["std_msgs/msg/Header"]
_Vector3 = _T["geometry_msgs/msg/Vector3"]


class DecodeError(ValueError):
    """Bytes that are not a valid message of the expected ROS type (or topic)."""


# -- shared helpers -------------------------------------------------------------------------------


def _header(stamp_ns: int, frame_id: str) -> Any:
    sec, nanosec = divmod(int(stamp_ns), _NS)
    if not -_INT32 <= sec < _INT32:
        raise ValueError(f"stamp {stamp_ns} ns does not fit builtin_interfaces/Time (int32 sec)")
    return _Header(stamp=_Time(sec=sec, nanosec=nanosec), frame_id=frame_id)


def _stamp_ns(header: Any, ros_type: str) -> int:
    if not 0 <= header.stamp.nanosec < _NS:
        raise DecodeError(f"{ros_type}: header stamp nanosec {header.stamp.nanosec} >= 1e9")
    return header.stamp.sec * _NS + header.stamp.nanosec


def _serialize(message: Any, ros_type: str) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(message, ros_type))


def _deserialize(data: bytes, ros_type: str) -> Any:
    if not data:
        raise DecodeError(f"{ros_type}: empty payload")
    try:
        return TYPESTORE.deserialize_cdr(data, ros_type)
    except Exception as exc:  # rosbags raises SerdeError, struct.error, IndexError, ...
        raise DecodeError(f"{ros_type}: not valid CDR ({type(exc).__name__}: {exc})") from exc


def _finite(ros_type: str, **values: float) -> None:
    bad = [f"{name}={value}" for name, value in values.items() if not math.isfinite(value)]
    if bad:
        raise DecodeError(f"{ros_type}: non-finite {', '.join(bad)}")


# -- images ---------------------------------------------------------------------------------------

# encoding -> (channels, cv2 conversion to BGR or None)
_ENCODINGS: dict[str, tuple[int, int | None]] = {
    "bgr8": (3, None),
    "rgb8": (3, cv2.COLOR_RGB2BGR),
    "mono8": (1, cv2.COLOR_GRAY2BGR),
    "8uc1": (1, cv2.COLOR_GRAY2BGR),
    "bgra8": (4, cv2.COLOR_BGRA2BGR),
    "rgba8": (4, cv2.COLOR_RGBA2BGR),
    "8uc3": (3, None),
}


def encode_image(
    frame: CameraFrame, *, compressed: bool = True, frame_id: str = "", jpeg_quality: int = 90
) -> bytes:
    """A CameraFrame as a CompressedImage (format "jpeg") or, not compressed, an Image bgr8."""
    image = frame.image
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3 or image.size == 0:
        raise ValueError(
            f"camera {frame.camera_id!r}: expected a non-empty BGR uint8 image (h, w, 3), "
            f"got {image.dtype} {image.shape}"
        )
    header = _header(frame.stamp_ns, frame_id)
    if compressed:
        ok, jpeg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
        if not ok:
            raise ValueError(f"camera {frame.camera_id!r}: JPEG encoding failed")
        msg = _T[COMPRESSED_IMAGE](header=header, format="jpeg", data=jpeg.reshape(-1))
        return _serialize(msg, COMPRESSED_IMAGE)
    height, width = image.shape[:2]
    msg = _T[IMAGE](
        header=header,
        height=height,
        width=width,
        encoding="bgr8",
        is_bigendian=0,
        step=width * 3,
        data=np.ascontiguousarray(image).reshape(-1),
    )
    return _serialize(msg, IMAGE)


def decode_image(
    data: bytes, ros_type: str, camera_id: str, limits: ImageLimits | None = None
) -> CameraFrame:
    """An Image (bgr8, rgb8, mono8, bgra8, rgba8) or CompressedImage (jpeg, png) as a BGR
    uint8 CameraFrame. Its size, from the header, must be within `limits` (the hard limits by
    default) before a pixel is decoded."""
    limits = limits or ImageLimits()
    if ros_type == IMAGE:
        msg = _deserialize(data, IMAGE)
        _check_size(limits, msg.width, msg.height, IMAGE)
        image = _raw_to_bgr(msg)
    elif ros_type == COMPRESSED_IMAGE:
        msg = _deserialize(data, COMPRESSED_IMAGE)
        image = _compressed_to_bgr(msg, limits)
    else:
        raise DecodeError(f"camera {camera_id!r}: {ros_type} is not {IMAGE} or {COMPRESSED_IMAGE}")
    return CameraFrame(_stamp_ns(msg.header, ros_type), camera_id, image)


def _check_size(limits: ImageLimits, width: int, height: int, ros_type: str) -> None:
    try:
        limits.check(width, height, ros_type)
    except ImageHeaderError as e:
        raise DecodeError(str(e)) from None


def _raw_to_bgr(msg: Any) -> np.ndarray:
    encoding = msg.encoding.lower()
    if encoding not in _ENCODINGS:
        raise DecodeError(
            f"{IMAGE}: unsupported encoding {msg.encoding!r} (supported: {', '.join(_ENCODINGS)})"
        )
    channels, conversion = _ENCODINGS[encoding]
    height, width, step = msg.height, msg.width, msg.step
    if height == 0 or width == 0:
        raise DecodeError(f"{IMAGE}: empty image {width}x{height}")
    if step < width * channels:
        raise DecodeError(f"{IMAGE}: step {step} < width {width} x {channels} channels")
    if len(msg.data) != height * step:
        raise DecodeError(
            f"{IMAGE}: data is {len(msg.data)} bytes, height {height} x step {step} "
            f"= {height * step} expected"
        )
    rows = np.asarray(msg.data, dtype=np.uint8).reshape(height, step)
    pixels = rows[:, : width * channels].reshape(height, width, channels)
    if conversion is None:
        return pixels.copy()
    return cv2.cvtColor(pixels, conversion)


def _compressed_to_bgr(msg: Any, limits: ImageLimits) -> np.ndarray:
    fmt = msg.format.lower()
    raw = bytes(msg.data)
    if "jpeg" in fmt or "jpg" in fmt:
        # OpenCV decodes a truncated JPEG to a grey-filled image: insist on the SOI and EOI markers.
        # Hardware encoders pad a frame after its EOI (ESP32 and ArduCAM cameras with zeros to the
        # end of their buffer, a Raspberry Pi's to 4 bytes): the padding is no part of the image.
        end = len(raw.rstrip(b"\x00\xff"))
        if not raw.startswith(b"\xff\xd8") or b"\xff\xd9" not in raw[max(0, end - 64) : end]:
            raise DecodeError(f"{COMPRESSED_IMAGE}: corrupt JPEG (no start or end marker)")
        scans = raw.count(b"\xff\xda")  # start of scan: 0xFF then 0xDA is stuffed in data
        if scans > MAX_JPEG_SCANS:
            raise DecodeError(
                f"{COMPRESSED_IMAGE}: corrupt JPEG of {scans} scans (a camera's has at most"
                f" {MAX_JPEG_SCANS}): refused undecoded"
            )
    elif "png" in fmt:
        if not raw.startswith(b"\x89PNG\r\n\x1a\n"):
            raise DecodeError(f"{COMPRESSED_IMAGE}: corrupt PNG (no signature)")
    else:
        raise DecodeError(f"{COMPRESSED_IMAGE}: unsupported format {msg.format!r} (jpeg, png)")
    try:
        width, height = compressed_size(raw, COMPRESSED_IMAGE)
    except ImageHeaderError as e:
        raise DecodeError(str(e)) from None
    _check_size(limits, width, height, COMPRESSED_IMAGE)
    try:
        # as sent: an EXIF orientation turned a frame 180 degrees (same size, bearings flipped)
        flags = cv2.IMREAD_COLOR | cv2.IMREAD_IGNORE_ORIENTATION
        image = cv2.imdecode(np.frombuffer(raw, dtype=np.uint8), flags)
    except cv2.error as e:
        raise DecodeError(
            f"{COMPRESSED_IMAGE}: {msg.format!r} data does not decode ({e})"
        ) from None
    if image is None or image.size == 0:
        raise DecodeError(f"{COMPRESSED_IMAGE}: {msg.format!r} data does not decode")
    return image


# -- odometry -------------------------------------------------------------------------------------


def encode_odometry(
    m: Odometry, *, frame_id: str = "odom", child_frame_id: str = "base_link"
) -> bytes:
    """Pose (x, y, yaw as a quaternion about z) in ``frame_id``; twist in the robot frame."""
    half = m.theta / 2.0
    pose = _T["geometry_msgs/msg/Pose"](
        position=_T["geometry_msgs/msg/Point"](x=m.x, y=m.y, z=0.0),
        orientation=_T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)
        ),
    )
    twist = _T["geometry_msgs/msg/Twist"](
        linear=_Vector3(x=m.vx, y=m.vy, z=0.0), angular=_Vector3(x=0.0, y=0.0, z=m.omega)
    )
    msg = _T[ODOMETRY](
        header=_header(m.stamp_ns, frame_id),
        child_frame_id=child_frame_id,
        pose=_T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=_T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )
    return _serialize(msg, ODOMETRY)


def decode_odometry(data: bytes) -> Odometry:
    """Odometry with theta the yaw of the pose quaternion; vx, vy, omega from the twist, which
    ROS gives in the child (robot) frame."""
    msg = _deserialize(data, ODOMETRY)
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    _finite(ODOMETRY, x=p.x, y=p.y, qx=q.x, qy=q.y, qz=q.z, qw=q.w, vx=lin.x, vy=lin.y, wz=ang.z)
    if q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w < 1e-12:
        raise DecodeError(f"{ODOMETRY}: orientation quaternion has zero norm")
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return Odometry(_stamp_ns(msg.header, ODOMETRY), p.x, p.y, yaw, lin.x, lin.y, ang.z)


# -- laser ----------------------------------------------------------------------------------------


def encode_laser_scan(m: LaserScan, *, frame_id: str = "laser") -> bytes:
    """A LaserScan whose angle_max is the angle of its last range."""
    ranges = np.asarray(m.ranges, dtype=np.float32).reshape(-1)
    if ranges.size == 0:
        raise ValueError("laser scan with no ranges")
    msg = _T[LASER_SCAN](
        header=_header(m.stamp_ns, frame_id),
        angle_min=m.angle_min,
        angle_max=m.angle_min + (ranges.size - 1) * m.angle_increment,
        angle_increment=m.angle_increment,
        time_increment=0.0,
        scan_time=0.0,
        range_min=0.0,
        range_max=m.range_max,
        ranges=ranges,
        intensities=np.zeros(0, dtype=np.float32),
    )
    return _serialize(msg, LASER_SCAN)


def decode_laser_scan(data: bytes) -> LaserScan:
    """Ranges as float64; NaN/inf ranges are kept (ROS's "no return"). The number of ranges must
    agree with angle_min, angle_max and angle_increment (to half an increment), and be at most
    MAX_SCAN_RANGES."""
    if len(data) > MAX_SCAN_BYTES:
        raise DecodeError(
            f"{LASER_SCAN}: {len(data)} bytes, more than a laser's {MAX_SCAN_RANGES} ranges"
        )
    msg = _deserialize(data, LASER_SCAN)
    _finite(
        LASER_SCAN,
        angle_min=msg.angle_min,
        angle_max=msg.angle_max,
        angle_increment=msg.angle_increment,
        range_max=msg.range_max,
    )
    n = len(msg.ranges)
    if n == 0:
        raise DecodeError(f"{LASER_SCAN}: no ranges")
    if n > MAX_SCAN_RANGES:
        raise DecodeError(f"{LASER_SCAN}: {n} ranges, more than a laser's {MAX_SCAN_RANGES}")
    span = msg.angle_max - msg.angle_min
    if msg.angle_increment == 0.0:
        if n != 1 or abs(span) > 1e-6:
            raise DecodeError(f"{LASER_SCAN}: angle_increment is 0 with {n} ranges")
    elif abs(span / msg.angle_increment - (n - 1)) > 0.5:
        expected = round(span / msg.angle_increment) + 1
        raise DecodeError(
            f"{LASER_SCAN}: {n} ranges but angle_min {msg.angle_min:.6g}, angle_max "
            f"{msg.angle_max:.6g}, angle_increment {msg.angle_increment:.6g} give {expected}"
        )
    return LaserScan(
        _stamp_ns(msg.header, LASER_SCAN),
        float(msg.angle_min),
        float(msg.angle_increment),
        np.asarray(msg.ranges, dtype=np.float64),
        float(msg.range_max),
    )


# -- velocity -------------------------------------------------------------------------------------


def encode_twist(m: VelocityCommand) -> bytes:
    """linear.x, linear.y, angular.z of a Twist (which has no header: the stamp is not sent)."""
    msg = _T[TWIST](
        linear=_Vector3(x=m.linear_x, y=m.linear_y, z=0.0),
        angular=_Vector3(x=0.0, y=0.0, z=m.angular_z),
    )
    return _serialize(msg, TWIST)


def decode_twist(data: bytes, stamp_ns: int) -> VelocityCommand:
    """A VelocityCommand stamped ``stamp_ns`` (the receive or log time: Twist has no header)."""
    msg = _deserialize(data, TWIST)
    _finite(TWIST, linear_x=msg.linear.x, linear_y=msg.linear.y, angular_z=msg.angular.z)
    return VelocityCommand(int(stamp_ns), msg.linear.x, msg.linear.y, msg.angular.z)


# -- pan/tilt as JointState -----------------------------------------------------------------------


def _joint_state(stamp_ns: int, joints: list[tuple[str, float, float]]) -> bytes:
    names = [name for camera, _, _ in joints for name in (f"{camera}_pan", f"{camera}_tilt")]
    positions = np.array([value for _, pan, tilt in joints for value in (pan, tilt)], dtype=float)
    msg = _T[JOINT_STATE](
        header=_header(stamp_ns, ""),
        name=names,
        position=positions,
        velocity=np.zeros(0),
        effort=np.zeros(0),
    )
    return _serialize(msg, JOINT_STATE)


def _pan_tilt_pairs(data: bytes) -> tuple[int, dict[str, tuple[float, float]]]:
    """stamp and {camera: (pan, tilt)} from a JointState: each camera with both a ``<camera>_pan``
    and a ``<camera>_tilt`` joint. Other joints are ignored (a robot's other joints may share
    the topic: a ``lidar_pan`` with no tilt refused every reading); a joint named twice, or a
    message beyond MAX_JOINT_STATE_BYTES (200k joints held the decoder 1.2 s), is an error."""
    if len(data) > MAX_JOINT_STATE_BYTES:
        raise DecodeError(
            f"{JOINT_STATE}: {len(data)} bytes, more than a robot's joints"
            f" ({MAX_JOINT_STATE_BYTES} at most)"
        )
    msg = _deserialize(data, JOINT_STATE)
    if len(msg.position) != len(msg.name):
        raise DecodeError(f"{JOINT_STATE}: {len(msg.name)} names but {len(msg.position)} positions")
    if len(set(msg.name)) != len(msg.name):
        twice = sorted({n for n in msg.name if list(msg.name).count(n) > 1})
        raise DecodeError(f"{JOINT_STATE}: joints named twice: {', '.join(twice)}")
    pans: dict[str, float] = {}
    tilts: dict[str, float] = {}
    for name, position in zip(msg.name, msg.position, strict=True):
        camera, _, axis = name.rpartition("_")
        if camera and axis == "pan":
            pans[camera] = float(position)
        elif camera and axis == "tilt":
            tilts[camera] = float(position)
    pairs = {c: (pans[c], tilts[c]) for c in sorted(pans.keys() & tilts.keys())}
    return _stamp_ns(msg.header, JOINT_STATE), pairs


def encode_pan_tilt_commands(stamp_ns: int, commands: Sequence[PanTiltCommand]) -> bytes:
    """A JointState with ``<camera>_pan`` and ``<camera>_tilt`` positions (radians)."""
    return _joint_state(stamp_ns, [(c.camera_id, c.pan, c.tilt) for c in commands])


def decode_pan_tilt_commands(data: bytes) -> list[PanTiltCommand]:
    """One PanTiltCommand per camera named in the JointState; NaN/inf angles are an error."""
    stamp_ns, cameras = _pan_tilt_pairs(data)
    for camera, (pan, tilt) in cameras.items():
        _finite(JOINT_STATE, **{f"{camera}_pan": pan, f"{camera}_tilt": tilt})
    return [PanTiltCommand(stamp_ns, camera, pan, tilt) for camera, (pan, tilt) in cameras.items()]


def encode_pan_tilt_states(stamp_ns: int, states: Sequence[PanTiltState]) -> bytes:
    """Like the commands; a failed camera (ok=False) is sent with NaN positions."""
    return _joint_state(
        stamp_ns,
        [
            (s.camera_id, s.pan, s.tilt) if s.ok else (s.camera_id, math.nan, math.nan)
            for s in states
        ],
    )


def decode_pan_tilt_states(data: bytes) -> list[PanTiltState]:
    """One PanTiltState per camera; a NaN position means the camera failed (ok=False)."""
    stamp_ns, cameras = _pan_tilt_pairs(data)
    states = []
    for camera, (pan, tilt) in cameras.items():
        if math.isnan(pan) or math.isnan(tilt):
            states.append(PanTiltState(stamp_ns, camera, math.nan, math.nan, ok=False))
            continue
        _finite(JOINT_STATE, **{f"{camera}_pan": pan, f"{camera}_tilt": tilt})
        states.append(PanTiltState(stamp_ns, camera, pan, tilt))
    return states
