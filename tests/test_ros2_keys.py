"""Zenoh keys in the bridge and rmw_zenoh styles, and rmw_zenoh's attachment, byte-exact."""

from __future__ import annotations

import contextlib

import pytest
import zenoh
from hypothesis import given, settings
from hypothesis import strategies as st
from tracklens.drivers.ros2.codec import DecodeError
from tracklens.drivers.ros2.keys import (
    ATTACHMENT_SIZE,
    KeyStyle,
    RmwAttachment,
    dds_type_name,
    parse_rmw_attachment,
    rmw_attachment,
    subscribe_key,
    topic_key,
)
from tracklens.drivers.ros2.types import IMAGE, ODOMETRY, TWIST, normalize_type, type_hash
from zenoh.ext import Int64, z_serialize

STRING = "std_msgs/msg/String"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"


def test_bridge_keys_are_the_topic_without_its_slash():
    assert topic_key(KeyStyle(), "/camera/image_raw", IMAGE) == "camera/image_raw"
    assert topic_key(KeyStyle(), "odom", ODOMETRY) == "odom"
    assert topic_key(KeyStyle(namespace="/bot1"), "/cmd_vel", TWIST) == "bot1/cmd_vel"
    assert subscribe_key(KeyStyle(namespace="bot1/"), "scan", TWIST) == "bot1/scan"


def test_rmw_zenoh_key_as_rmw_zenoh_builds_it():
    # rmw_zenoh docs/design.md and liveliness_utils.cpp (TopicInfo): domain 0, topic /chatter,
    # std_msgs/msg/String -> "0/chatter/std_msgs::msg::dds_::String_/RIHS01_df66..."
    style = KeyStyle("rmw_zenoh")
    assert (
        topic_key(style, "/chatter", STRING)
        == f"0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    )
    namespaced = KeyStyle("rmw_zenoh", namespace="robot1", domain_id=42)
    assert topic_key(namespaced, "camera/image_raw", IMAGE) == (
        "42/robot1/camera/image_raw/sensor_msgs::msg::dds_::Image_/"
        "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
    )
    assert (
        subscribe_key(namespaced, "odom", ODOMETRY)
        == "42/robot1/odom/nav_msgs::msg::dds_::Odometry_/*"
    )
    assert dds_type_name("geometry_msgs/msg/Twist") == "geometry_msgs::msg::dds_::Twist_"


@pytest.mark.parametrize("style", [KeyStyle(), KeyStyle("rmw_zenoh", "ns", 3)])
@pytest.mark.parametrize("topic", ["odom", "/pan_tilt/joint_states", "left/image_raw/compressed"])
def test_keys_are_valid_zenoh_and_the_subscriber_matches_the_publisher(style, topic):
    put = zenoh.KeyExpr(topic_key(style, topic, IMAGE))
    sub = zenoh.KeyExpr(subscribe_key(style, topic, IMAGE))
    assert sub.includes(put)
    other = zenoh.KeyExpr(topic_key(style, "other_topic", IMAGE))
    assert not sub.intersects(other)


@pytest.mark.parametrize(
    ("kwargs", "problem"),
    [
        ({"style": "dds"}, "key style 'dds' is not one of bridge, rmw_zenoh"),
        ({"domain_id": -1}, "domain_id must be >= 0"),
        ({"domain_id": True}, "domain_id must be an integer"),
        ({"namespace": "a b"}, "namespace 'a b' is not a ROS 2 name"),
    ],
)
def test_key_style_validation(kwargs, problem):
    with pytest.raises(ValueError, match=problem):
        KeyStyle(**kwargs)


@pytest.mark.parametrize("topic", ["", "/", "a//b", "2d/scan", "scan/*", "odom#1", "cam/$x"])
def test_topic_names_that_cannot_be_keys(topic):
    with pytest.raises(ValueError, match="is not a ROS 2 name"):
        topic_key(KeyStyle(), topic, ODOMETRY)


def test_attachment_byte_exact():
    # rmw_zenoh_cpp/src/detail/attachment_helpers.cpp (AttachmentData::serialize_to_zbytes):
    # zenoh-ext serializer: int64 sequence_number, int64 source_timestamp, std::array<uint8_t, 16>
    # source_gid as a sequence (LEB128 length 16, then the bytes)
    gid = bytes(range(0xA0, 0xB0))
    data = rmw_attachment(7, 1_700_000_000_000_000_123, gid)
    expected = bytes.fromhex(
        "0700000000000000"  # sequence_number 7, little endian
        "7b002a36fe9c9717"  # source_timestamp 1_700_000_000_000_000_123 ns
        "10"  # gid length 16
        "a0a1a2a3a4a5a6a7a8a9aaabacadaeaf"
    )
    assert len(data) == ATTACHMENT_SIZE == 33
    assert data == expected
    # the same bytes from zenoh's own serializer (the one rmw_zenoh uses, through zenoh-cpp)
    reference = z_serialize((Int64(7), Int64(1_700_000_000_000_000_123), gid)).to_bytes()
    assert data == reference
    assert parse_rmw_attachment(data) == RmwAttachment(7, 1_700_000_000_000_000_123, gid)


def test_attachment_negative_values_and_bad_arguments():
    gid = b"\xff" * 16
    assert parse_rmw_attachment(rmw_attachment(-1, -5, gid)) == RmwAttachment(-1, -5, gid)
    with pytest.raises(ValueError, match="gid must be 16 bytes, got 24"):
        rmw_attachment(1, 2, bytes(24))
    with pytest.raises(ValueError, match="int64 range"):
        rmw_attachment(2**63, 0, gid)


@pytest.mark.parametrize(
    ("data", "problem"),
    [
        (b"", "0 bytes, 33 expected"),
        (bytes(32), "32 bytes, 33 expected"),
        (bytes(34), "34 bytes, 33 expected"),
        (bytes(16) + b"\x18" + bytes(16), "gid length is 24"),
    ],
)
def test_malformed_attachments(data, problem):
    with pytest.raises(DecodeError, match=problem):
        parse_rmw_attachment(data)


@settings(max_examples=200, deadline=None)
@given(data=st.binary(max_size=64))
def test_fuzz_attachment_raises_only_decode_error(data):
    with contextlib.suppress(DecodeError):
        parsed = parse_rmw_attachment(data)
        assert (
            rmw_attachment(parsed.sequence_number, parsed.source_timestamp_ns, parsed.gid) == data
        )


def test_type_hashes_match_published_ones():
    # std_msgs/String: rmw_zenoh's design doc; Image and Twist: `ros2 topic info -v` on Jazzy
    assert type_hash("std_msgs/msg/String") == (
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    )
    assert type_hash(IMAGE) == (
        "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
    )
    assert type_hash(TWIST) == (
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
    )
    with pytest.raises(ValueError, match="unknown ROS 2 message type 'foo/msg/Bar'"):
        type_hash("foo/msg/Bar")


def test_normalize_type():
    assert normalize_type("sensor_msgs/Image") == IMAGE
    assert normalize_type("sensor_msgs::msg::dds_::Image_") == IMAGE
    assert normalize_type(IMAGE) == IMAGE


def test_a_sample_stamped_before_1970_takes_the_time_it_arrived():
    """An attachment stamp of -1 became the MCAP log time, and one such sample lost a whole
    `tracklens record` file."""
    import time
    from types import SimpleNamespace

    from tracklens.drivers.zenoh_link import _stamp_of

    def sample(stamp: int) -> SimpleNamespace:
        data = rmw_attachment(1, stamp, bytes(16))
        return SimpleNamespace(attachment=SimpleNamespace(to_bytes=lambda: data))

    assert _stamp_of(sample(1_700_000_000_000_000_123)) == 1_700_000_000_000_000_123
    before = time.time_ns()
    assert before <= _stamp_of(sample(-1)) <= time.time_ns()
