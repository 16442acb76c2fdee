"""ROS 2 CDR codecs: round trips checked against rosbags' own deserializer, a hand-built Image,
the topic mapping, the schema text and the type hashes."""

from __future__ import annotations

import math
import struct

import cv2
import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from tracklens.drivers.messages import (
    CameraFrame,
    LaserScan,
    Odometry,
    PanTiltCommand,
    PanTiltState,
    VelocityCommand,
)
from tracklens.drivers.ros2 import codec
from tracklens.drivers.ros2.codec import DecodeError
from tracklens.drivers.ros2.topics import (
    RawMessage,
    Ros2Codec,
    TopicNames,
    topic_names_from_mapping,
)
from tracklens.drivers.ros2.types import (
    COMPRESSED_IMAGE,
    IMAGE,
    JOINT_STATE,
    LASER_SCAN,
    ODOMETRY,
    TWIST,
    TYPESTORE,
    msgdef,
    normalize_type,
    type_hash,
)

from tests.ros2_samples import STAMP, T, cdr, compressed, header, rosbags_decode, sample_image

# -- round trips ----------------------------------------------------------------------------------


def test_compressed_image_round_trip_and_rosbags_view():
    image = sample_image()
    data = codec.encode_image(CameraFrame(STAMP, "ball", image), frame_id="cam", jpeg_quality=95)
    msg = rosbags_decode(data, COMPRESSED_IMAGE)
    assert msg.format == "jpeg"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_700_000_000, 123_456_789)
    assert msg.header.frame_id == "cam"
    assert bytes(msg.data[:2]) == b"\xff\xd8"
    frame = codec.decode_image(data, COMPRESSED_IMAGE, "ball")
    assert (frame.stamp_ns, frame.camera_id) == (STAMP, "ball")
    assert frame.image.shape == image.shape and frame.image.dtype == np.uint8
    assert np.abs(frame.image.astype(int) - image).mean() < 3.0  # JPEG at quality 95
    decoded = cv2.imdecode(np.asarray(msg.data), cv2.IMREAD_COLOR)
    assert np.array_equal(frame.image, decoded)


def test_raw_image_round_trip_is_exact():
    image = sample_image(1)
    data = codec.encode_image(CameraFrame(STAMP, "left", image), compressed=False)
    msg = rosbags_decode(data, IMAGE)
    assert (msg.height, msg.width, msg.encoding, msg.step) == (48, 64, "bgr8", 64 * 3)
    assert bytes(msg.data) == image.tobytes()
    frame = codec.decode_image(data, IMAGE, "left")
    assert frame.stamp_ns == STAMP and np.array_equal(frame.image, image)


def hand_built_image() -> bytes:
    """A 3x2 bgr8 Image, stamp 1.5 s, frame "cam", written out field by field (CDR little endian,
    4-byte alignment after the 4-byte encapsulation header)."""
    pixels = bytes(range(18))
    body = struct.pack("<iI", 1, 500_000_000)  # builtin_interfaces/Time
    body += struct.pack("<I", 4) + b"cam\x00"  # frame_id, length with its NUL
    body += struct.pack("<II", 2, 3)  # height, width
    body += struct.pack("<I", 5) + b"bgr8\x00"  # encoding
    body += b"\x00"  # is_bigendian
    body += b"\x00\x00"  # align step to 4
    body += struct.pack("<I", 9)  # step
    body += struct.pack("<I", 18) + pixels  # data
    return b"\x00\x01\x00\x00" + body


def test_image_from_hand_built_cdr():
    frame = codec.decode_image(hand_built_image(), IMAGE, "ball")
    assert frame.stamp_ns == 1_500_000_000
    assert frame.image.shape == (2, 3, 3)
    assert frame.image[1, 2].tolist() == [15, 16, 17]
    again = CameraFrame(frame.stamp_ns, "ball", frame.image)
    assert codec.encode_image(again, compressed=False, frame_id="cam") == hand_built_image()


@pytest.mark.parametrize(
    ("encoding", "channels", "to_bgr"),
    [
        ("rgb8", 3, lambda a: a[..., ::-1]),
        ("mono8", 1, lambda a: np.repeat(a, 3, axis=2)),
        ("bgra8", 4, lambda a: a[..., :3]),
        ("rgba8", 4, lambda a: a[..., 2::-1]),
    ],
)
def test_image_encodings_and_padded_step(encoding, channels, to_bgr):
    rng = np.random.default_rng(2)
    height, width, pad = 5, 7, 3
    pixels = rng.integers(0, 256, (height, width, channels), dtype=np.uint8)
    rows = np.zeros((height, width * channels + pad), dtype=np.uint8)
    rows[:, : width * channels] = pixels.reshape(height, -1)
    msg = T[IMAGE](
        header=header(),
        height=height,
        width=width,
        encoding=encoding,
        is_bigendian=0,
        step=width * channels + pad,
        data=rows.reshape(-1),
    )
    frame = codec.decode_image(cdr(msg, IMAGE), IMAGE, "right")
    assert np.array_equal(frame.image, to_bgr(pixels))


def test_png_compressed_image():
    image = sample_image(3)
    ok, png = cv2.imencode(".png", image)
    assert ok
    msg = T[COMPRESSED_IMAGE](header=header(), format="bgr8; png compressed bgr8", data=png.ravel())
    frame = codec.decode_image(cdr(msg, COMPRESSED_IMAGE), COMPRESSED_IMAGE, "ball")
    assert np.array_equal(frame.image, image)


@pytest.mark.parametrize("theta", [0.0, 0.7, -2.5, math.pi - 1e-9])
def test_odometry_round_trip(theta):
    odom = Odometry(STAMP, 1.25, -3.5, theta, 0.4, -0.1, 0.3)
    data = codec.encode_odometry(odom)
    msg = rosbags_decode(data, ODOMETRY)
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    q = msg.pose.pose.orientation
    assert (q.x, q.y) == (0.0, 0.0) and math.isclose(math.atan2(q.z, q.w) * 2, theta, abs_tol=1e-9)
    assert (msg.twist.twist.linear.x, msg.twist.twist.angular.z) == (0.4, 0.3)
    back = codec.decode_odometry(data)
    assert back.stamp_ns == STAMP
    assert (back.x, back.y, back.vx, back.vy, back.omega) == (1.25, -3.5, 0.4, -0.1, 0.3)
    assert math.isclose(back.theta, theta, abs_tol=1e-9)


def test_odometry_yaw_from_a_general_quaternion():
    # a 30 degree yaw composed with a small roll: the yaw survives
    roll, yaw = 0.1, math.radians(30)
    qx, qw_r = math.sin(roll / 2), math.cos(roll / 2)
    qz, qw_y = math.sin(yaw / 2), math.cos(yaw / 2)
    # q = q_yaw * q_roll
    q = T["geometry_msgs/msg/Quaternion"](x=qw_y * qx, y=qz * qx, z=qz * qw_r, w=qw_y * qw_r)
    msg = rosbags_decode(codec.encode_odometry(Odometry(STAMP, 0, 0, 0, 0, 0, 0)), ODOMETRY)
    msg.pose.pose.orientation = q
    assert math.isclose(codec.decode_odometry(cdr(msg, ODOMETRY)).theta, yaw, abs_tol=1e-9)


def test_laser_scan_round_trip_keeps_no_returns():
    ranges = np.array([1.5, np.nan, np.inf, 0.25, 7.0])
    scan = LaserScan(STAMP, -1.0, 0.5, ranges, 8.0)
    data = codec.encode_laser_scan(scan)
    msg = rosbags_decode(data, LASER_SCAN)
    assert msg.header.frame_id == "laser"
    assert math.isclose(msg.angle_max, 1.0) and msg.range_max == 8.0
    assert msg.ranges.dtype == np.float32 and len(msg.ranges) == 5
    back = codec.decode_laser_scan(data)
    assert back.ranges.dtype == np.float64
    np.testing.assert_array_equal(back.ranges, ranges)  # NaN == NaN here, inf kept
    assert (back.stamp_ns, back.angle_min, back.angle_increment) == (STAMP, -1.0, 0.5)


def test_twist_round_trip():
    data = codec.encode_twist(VelocityCommand(STAMP, 0.5, -0.2, 1.1, "follow"))
    msg = rosbags_decode(data, TWIST)
    assert (msg.linear.x, msg.linear.y, msg.linear.z) == (0.5, -0.2, 0.0)
    assert (msg.angular.x, msg.angular.y, msg.angular.z) == (0.0, 0.0, 1.1)
    assert codec.decode_twist(data, 42) == VelocityCommand(42, 0.5, -0.2, 1.1)


def test_pan_tilt_commands_round_trip():
    commands = [PanTiltCommand(STAMP, "left", 0.1, -0.2), PanTiltCommand(STAMP, "right", -0.3, 0.4)]
    data = codec.encode_pan_tilt_commands(STAMP, commands)
    msg = rosbags_decode(data, JOINT_STATE)
    assert msg.name == ["left_pan", "left_tilt", "right_pan", "right_tilt"]
    assert msg.position.tolist() == [0.1, -0.2, -0.3, 0.4]
    assert codec.decode_pan_tilt_commands(data) == commands


def test_pan_tilt_states_failed_camera_is_nan_and_back():
    states = [
        PanTiltState(STAMP, "left", 0.2, 0.1),
        PanTiltState(STAMP, "right", 0.5, 0.5, ok=False),
    ]
    data = codec.encode_pan_tilt_states(STAMP, states)
    msg = rosbags_decode(data, JOINT_STATE)
    assert msg.position[:2].tolist() == [0.2, 0.1] and np.isnan(msg.position[2:]).all()
    left, right = codec.decode_pan_tilt_states(data)
    assert left == states[0]
    assert right.camera_id == "right" and right.ok is False and math.isnan(right.pan)


def test_joint_state_with_other_joints_and_underscored_camera():
    msg = T[JOINT_STATE](
        header=header(),
        name=["wheel_left", "front_cam_tilt", "front_cam_pan"],
        position=np.array([9.0, -0.5, 0.25]),
        velocity=np.zeros(0),
        effort=np.zeros(0),
    )
    assert codec.decode_pan_tilt_commands(cdr(msg, JOINT_STATE)) == [
        PanTiltCommand(STAMP, "front_cam", 0.25, -0.5)
    ]


def test_stamp_conversion_and_range():
    data = codec.encode_twist(VelocityCommand(0, 0, 0, 0))
    assert len(data) == 4 + 6 * 8
    odom = rosbags_decode(codec.encode_odometry(Odometry(-1, 0, 0, 0, 0, 0, 0)), ODOMETRY)
    assert (odom.header.stamp.sec, odom.header.stamp.nanosec) == (-1, 999_999_999)
    with pytest.raises(ValueError, match="int32"):
        codec.encode_odometry(Odometry(2**31 * 10**9, 0, 0, 0, 0, 0, 0))


# -- topics and Ros2Codec -------------------------------------------------------------------------


def all_messages() -> list[object]:
    return [
        CameraFrame(STAMP, "ball", sample_image(4)),
        CameraFrame(STAMP + 1, "left", sample_image(5)),
        CameraFrame(STAMP + 2, "right", sample_image(6)),
        Odometry(STAMP, 1, 2, 0.5, 0.1, 0.0, 0.2),
        LaserScan(STAMP, -2.0, 0.01, np.linspace(0.5, 4, 401), 10.0),
        VelocityCommand(STAMP, 0.3, 0.0, -0.4),
        PanTiltCommand(STAMP, "left", 0.1, 0.05),
        PanTiltState(STAMP, "right", -0.1, 0.05),
    ]


@pytest.mark.parametrize("compressed_images", [True, False])
def test_codec_topics_and_round_trip(compressed_images):
    ros = Ros2Codec(TopicNames(compressed=compressed_images))
    raws = [raw for m in all_messages() for raw in ros.encode(m)]
    suffix = "/compressed" if compressed_images else ""
    image_type = COMPRESSED_IMAGE if compressed_images else IMAGE
    assert [(r.topic, r.ros_type) for r in raws] == [
        (f"camera/image_raw{suffix}", image_type),
        (f"left/image_raw{suffix}", image_type),
        (f"right/image_raw{suffix}", image_type),
        ("odom", ODOMETRY),
        ("scan", LASER_SCAN),
        ("cmd_vel", TWIST),
        ("pan_tilt/command", JOINT_STATE),
        ("pan_tilt/joint_states", JOINT_STATE),
    ]
    decoded = [m for raw in raws for m in ros.decode(raw)]
    for sent, got in zip(all_messages(), decoded, strict=True):
        assert type(got) is type(sent) and got.stamp_ns == sent.stamp_ns
        if isinstance(sent, CameraFrame):
            assert got.camera_id == sent.camera_id
            assert np.abs(got.image.astype(int) - sent.image).mean() < 3.0
        elif isinstance(sent, LaserScan):
            np.testing.assert_allclose(got.ranges, sent.ranges, rtol=1e-6)
        else:
            assert got == sent
    assert ros.subscriptions()[0] == (f"camera/image_raw{suffix}", image_type)


def test_a_run_subscribes_to_its_own_cameras_only():
    """A ball run decoded the follower's two cameras' JPEGs for nothing (and ran them)."""
    import inspect

    from tracklens.app.runs.follow import FollowRun
    from tracklens.app.sources.ros_graph import RUN_CAMERAS

    follow_cameras = inspect.signature(FollowRun).parameters["camera_ids"].default
    assert {"ball": ("ball",), "follow": follow_cameras} == RUN_CAMERAS
    topics = [topic for topic, _ in Ros2Codec().subscriptions(RUN_CAMERAS["ball"])]
    assert [t for t in topics if "image" in t] == ["camera/image_raw/compressed"]
    topics = [topic for topic, _ in Ros2Codec().subscriptions(RUN_CAMERAS["follow"])]
    assert [t for t in topics if "image" in t] == [
        "left/image_raw/compressed",
        "right/image_raw/compressed",
    ]


def test_codec_decode_rules():
    ros = Ros2Codec()
    odom = ros.encode(Odometry(STAMP, 1, 2, 0, 0, 0, 0))[0]
    # a bag's absolute topic name and a ROS 1 style type name still decode
    assert ros.decode(RawMessage("/odom", "nav_msgs/Odometry", 0, odom.data))[0].x == 1
    assert ros.decode(RawMessage("tf", "tf2_msgs/msg/TFMessage", 0, b"junk")) == []
    raw = ros.encode(CameraFrame(STAMP, "ball", sample_image()))
    uncompressed = Ros2Codec(TopicNames(compressed=False)).encode(
        CameraFrame(STAMP, "ball", sample_image())
    )
    assert ros.decode(uncompressed[0])[0].camera_id == "ball"  # raw topic accepted too
    with pytest.raises(
        DecodeError, match="'odom' carries nav_msgs/msg/Odometry, got a geometry_msgs"
    ):
        ros.decode(RawMessage("odom", TWIST, 0, codec.encode_twist(VelocityCommand(0, 0, 0, 0))))
    with pytest.raises(DecodeError, match=r"topic 'camera/image_raw/compressed': .*corrupt JPEG"):
        ros.decode(RawMessage(raw[0].topic, raw[0].ros_type, 0, compressed(b"\xff\xd8xx")))
    with pytest.raises(ValueError, match="no topic for camera 'top'"):
        ros.encode(CameraFrame(STAMP, "top", sample_image()))
    with pytest.raises(TypeError, match="no ROS topic for a str"):
        ros.encode("hello")
    assert ros.publications() == [("cmd_vel", TWIST), ("pan_tilt/command", JOINT_STATE)]


def test_topic_names_mapping():
    names = topic_names_from_mapping({"odom": "/robot1/odom", "compressed": False})
    assert names.odom == "robot1/odom" and names.compressed is False and names.scan == "scan"
    assert Ros2Codec(names).encode(Odometry(0, 0, 0, 0, 0, 0, 0))[0].topic == "robot1/odom"
    with pytest.raises(ValueError, match=r"unknown topic key.*laser"):
        topic_names_from_mapping({"laser": "scan"})
    with pytest.raises(ValueError, match="compressed must be a bool"):
        topic_names_from_mapping({"compressed": "yes"})
    with pytest.raises(ValueError, match="odom must be a str"):
        topic_names_from_mapping({"odom": 3})
    with pytest.raises(ValueError, match="topic scan 'a//b' is not a ROS 2 name"):
        TopicNames(scan="a//b")
    with pytest.raises(ValueError, match="both 'camera/image_raw/compressed'"):
        TopicNames(odom="camera/image_raw/compressed")


# -- schema text and type hashes ------------------------------------------------------------------


@pytest.mark.parametrize(
    "ros_type", [IMAGE, COMPRESSED_IMAGE, ODOMETRY, LASER_SCAN, TWIST, JOINT_STATE]
)
def test_msgdef_parses_back_to_the_same_types(ros_type):
    text = msgdef(ros_type)
    sections = text.split("=" * 80 + "\n")
    store = get_typestore(Stores.EMPTY)
    types = get_types_from_msg(sections[0], ros_type)
    for section in sections[1:]:
        first, _, body = section.partition("\n")
        assert first.startswith("MSG: ")
        types.update(get_types_from_msg(body, normalize_type(first[5:])))
    store.register(types)
    assert store.fielddefs[ros_type] == TYPESTORE.fielddefs[ros_type]
    assert store.hash_rihs01(ros_type) == type_hash(ros_type)
