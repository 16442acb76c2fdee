"""rmw_zenoh graph tokens, GIDs and the attachment, against recorded rmw_zenoh output; and over
loopback, what a plain zenoh peer sees of a tracklens run in the rmw_zenoh style."""

from __future__ import annotations

import time

import pytest
import xxhash
import zenoh
from tracklens.app.config import RosConfig
from tracklens.app.sources.ros_graph import graph_report, needed_topics
from tracklens.app.sources.zenoh import ZenohSource
from tracklens.drivers.messages import VelocityCommand
from tracklens.drivers.ros2.graph import (
    HUMBLE_HASH,
    NODE,
    PUBLISHER,
    SUBSCRIBER,
    Entity,
    Qos,
    RobotGraph,
    parse_token,
)
from tracklens.drivers.ros2.keys import KeyStyle, parse_rmw_attachment
from tracklens.drivers.ros2.topics import Ros2Codec, TopicNames
from tracklens.drivers.ros2.types import TWIST
from tracklens.drivers.zenoh_link import ZenohLink, session_config

from tests.net import free_endpoint, wait_for

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
# Tokens that `ros2 topic echo /chatter` (Jazzy, rmw_zenoh) declared, as quoted in the comments
# of roslibrust's zenoh test bed (Carter12s/roslibrust, the "Example from ros2 topic echo" lines).
ROS2CLI_NODE = "@ros2_lv/0/22363ddafe5dc19901b95b42cce0393b/0/0/NN/%/%/_ros2cli_1106"
ROS2CLI_SUB = (
    "@ros2_lv/0/22363ddafe5dc19901b95b42cce0393b/0/4/MS/%/%/_ros2cli_1106/%chatter/"
    f"std_msgs::msg::dds_::String_/{STRING_HASH}/::,5:,:,:,,"
)
# The attachment rmw_zenoh sent with a /chatter sample of `ros2 topic pub` (same source).
ROS2CLI_ATTACHMENT = bytes.fromhex(
    "0400000000000000e3e2c2cf003e621810c63a35bee987062d540cb3f1641c0ef2"
)


def test_ros2cli_tokens_parse_and_rebuild_byte_for_byte():
    node = parse_token(ROS2CLI_NODE)
    assert (node.kind, node.domain_id, node.nid, node.eid) == (NODE, 0, 0, 0)
    assert (node.namespace, node.enclave, node.node) == ("/", "/", "_ros2cli_1106")
    assert node.keyexpr == ROS2CLI_NODE
    sub = parse_token(ROS2CLI_SUB)
    assert (sub.kind, sub.eid, sub.topic) == (SUBSCRIBER, 4, "/chatter")
    assert sub.ros_type == "std_msgs::msg::dds_::String_"
    assert sub.type_hash == STRING_HASH and sub.distro == "jazzy"
    assert sub.qos == Qos(depth=5)  # reliable, volatile, keep last: rmw_zenoh's defaults left out
    assert sub.keyexpr == ROS2CLI_SUB
    # the same subscriber built from its parts gives rmw_zenoh's string
    built = Entity(
        0,
        "22363ddafe5dc19901b95b42cce0393b",
        0,
        4,
        SUBSCRIBER,
        "_ros2cli_1106",
        topic="/chatter",
        ros_type="std_msgs::msg::dds_::String_",
        type_hash=STRING_HASH,
        qos=Qos(depth=5),
    )
    assert built.keyexpr == ROS2CLI_SUB


def test_rmw_zenoh_attachment_and_gid_layout():
    att = parse_rmw_attachment(ROS2CLI_ATTACHMENT)
    assert att.sequence_number == 4
    assert 1.7e18 < att.source_timestamp_ns < 1.8e18  # a publish time (2025), ns since 1970
    # a GID is XXH3-128 of the token, low 64 bits first, both little endian
    # (liveliness_utils.cpp Entity::Entity); XXH3-128("") is 99aa06d3014798d86001c324468d497f
    gid = Entity(0, "z", 0, 0, NODE, "n").gid
    assert len(gid) == 16
    empty = xxhash.xxh3_128_intdigest(b"")
    assert f"{empty:032x}" == "99aa06d3014798d86001c324468d497f"
    assert empty.to_bytes(16, "little")[:8] == (empty & (2**64 - 1)).to_bytes(8, "little")


def test_qos_strings_as_rmw_zenoh_writes_them():
    assert Qos().keyexpr() == "::,10:,:,:,,"  # rmw_qos_profile_default
    assert Qos(reliability=2, depth=5).keyexpr() == "2::,5:,:,:,,"  # sensor data
    assert Qos(depth=42).keyexpr() == "::,:,:,:,,"  # everything rmw_zenoh's default
    assert Qos.parse("2:1:1,7:,:,:,,") == Qos(2, 1, 1, 7)
    with pytest.raises(ValueError, match="QoS"):
        Qos.parse("1:2")


@pytest.mark.parametrize(
    "token",
    [
        "@ros2_lv/0/z/0/0/NN/%/%",  # no node name
        "@ros2_lv/x/z/0/0/NN/%/%/n",  # domain not a number
        "@ros2_lv/0/z/0/1/MP/%/%/n/%t",  # a publisher without type, hash, QoS
        "@ros2_lv/0/z/0/1/XX/%/%/n",  # unknown kind
        "tracklens/alive/robot/r1/a/b/c/d",
    ],
)
def test_bad_tokens_are_value_errors(token):
    with pytest.raises(ValueError):
        parse_token(token)


def test_humble_keys_and_tokens_carry_type_hash_not_supported():
    from tracklens.drivers.ros2.keys import topic_key

    assert topic_key(KeyStyle("rmw_zenoh", distro="humble"), "cmd_vel", TWIST) == (
        f"0/cmd_vel/geometry_msgs::msg::dds_::Twist_/{HUMBLE_HASH}"
    )
    with pytest.raises(ValueError, match="distro"):
        KeyStyle("rmw_zenoh", distro="iron")


def _robot_tokens(distro_hash: str, topics: list[str]) -> list[Entity]:
    node = Entity(0, "aa", 0, 0, NODE, "camera_driver", namespace="/bot")
    pubs = [
        Entity(
            0,
            "aa",
            0,
            i + 1,
            PUBLISHER,
            "camera_driver",
            "/bot",
            "/",
            t,
            "x::msg::dds_::Y_",
            distro_hash,
            Qos(),
        )
        for i, t in enumerate(topics)
    ]
    return [node, *pubs]


def test_graph_report_distro_nodes_and_missing_publishers():
    needed = needed_topics(TopicNames(), "ball")
    humble = RobotGraph.of(_robot_tokens(HUMBLE_HASH, ["/camera/image_raw/compressed"]))
    report = graph_report(humble, "auto", needed, 0)
    assert (report.distro, report.distro_source) == ("humble", "the robot's tokens")
    texts = [t for _, t in report.events]
    assert any("/bot/camera_driver" in t for t in texts)
    assert ("WARN", "no publisher of /odom in the robot's graph") in report.events
    assert not any("camera/image_raw" in t for t in texts[1:])  # the compressed one is there
    # configured jazzy against a humble robot: told why the robot will not move
    clash = graph_report(humble, "jazzy", needed, 0)
    assert clash.distro == "jazzy" and any("type hashes" in t for _, t in clash.events)
    empty = graph_report(RobotGraph(), "auto", needed, 7)
    assert (empty.distro, empty.distro_source) == ("jazzy", "default")
    assert "no ROS node on domain 7" in empty.events[0][1]


def test_domain_from_environment_and_config():
    assert RosConfig().domain({}) == (0, "default")
    assert RosConfig().domain({"ROS_DOMAIN_ID": "42"}) == (42, "ROS_DOMAIN_ID")
    assert RosConfig(domain_id=3).domain({"ROS_DOMAIN_ID": "42"}) == (3, "[ros] domain_id")
    assert RosConfig().keys({"ROS_DOMAIN_ID": "7"}).domain_id == 7
    with pytest.raises(ValueError, match="ROS_DOMAIN_ID"):
        RosConfig().domain({"ROS_DOMAIN_ID": "seven"})


@pytest.mark.parametrize("distro", ["jazzy", "humble"])
def test_a_plain_peer_sees_tracklens_in_the_ros_graph_on_domain_7(distro, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "7")
    endpoint = free_endpoint()
    ros = RosConfig(key_style="rmw_zenoh", distro="auto")
    peer = zenoh.open(session_config(mode="router", listen=[endpoint]))
    tokens: list[str] = []
    keys: list[str] = []
    attachments: list[bytes] = []
    # the robot: a node whose camera publisher says which distro it is
    robot_hash = HUMBLE_HASH if distro == "humble" else "RIHS01_" + "0" * 64
    robot = [
        peer.liveliness().declare_token(e.keyexpr)
        for e in [
            Entity(7, "bb", 0, 0, NODE, "cam"),
            Entity(
                7,
                "bb",
                0,
                1,
                PUBLISHER,
                "cam",
                topic="/camera/image_raw/compressed",
                ros_type="sensor_msgs::msg::dds_::CompressedImage_",
                type_hash=robot_hash,
            ),
        ]
    ]
    peer.liveliness().declare_subscriber(
        "@ros2_lv/7/**", lambda s: tokens.append(str(s.key_expr)), history=True
    )

    def on_data(sample: zenoh.Sample) -> None:
        keys.append(str(sample.key_expr))
        attachments.append(sample.attachment.to_bytes())

    peer.declare_subscriber("7/**", on_data)
    link = ZenohLink.open(session_config(connect=[endpoint]), ros.keys(), "tracker-1")
    source = ZenohSource(link, Ros2Codec(), ros=ros)
    try:
        events = source.read_graph()
        assert link.style.distro == distro  # detected from the robot's token
        assert any("no publisher of /odom" in t for _, t in events)
        codec = Ros2Codec()
        link.subscribe(codec.subscriptions(), lambda raw: None)
        before = time.time_ns()
        for raw in codec.encode(VelocityCommand(5, 0.2, 0.0, 0.1)):
            link.publish(raw)
        assert wait_for(lambda: keys)
        mine = [t for t in tokens if f"/{link.zid}/" in t]
        assert any(t.endswith("/NN/%/%/tracklens_tracker_1") for t in mine)
        (cmd_pub,) = [t for t in mine if "/MP/" in t and "%cmd_vel/" in t]
        image_subs = [t for t in mine if "/MS/" in t and "%camera%image_raw%compressed/" in t]
        assert len(image_subs) == 1
        want_hash = HUMBLE_HASH if distro == "humble" else "RIHS01_9c45bf16"
        assert f"/geometry_msgs::msg::dds_::Twist_/{want_hash}" in cmd_pub
        assert keys[0].startswith("7/cmd_vel/geometry_msgs::msg::dds_::Twist_/")
        assert (HUMBLE_HASH in keys[0]) == (distro == "humble")
        att = parse_rmw_attachment(attachments[0])
        assert att.gid == parse_token(cmd_pub).gid  # the publisher's own GID
        assert att.gid != link.node.gid
        assert before <= att.source_timestamp_ns <= time.time_ns()  # the publish time, not 5
        assert source.health.notes["ros"] == (
            f"rmw_zenoh domain 7 (ROS_DOMAIN_ID), distro {distro} (the robot's tokens)"
        )
    finally:
        link.close()
        for token in robot:
            token.undeclare()
        peer.close()


def test_ros_table_distro_and_domain(tmp_path):
    from tracklens.app.config import ConfigError, load_ros_config

    path = tmp_path / "robot.toml"
    path.write_text('[ros]\nkey_style = "rmw_zenoh"\ndistro = "humble"\ndomain_id = 42\n')
    ros = load_ros_config(path)
    assert ros.keys({"ROS_DOMAIN_ID": "7"}) == KeyStyle("rmw_zenoh", "", 42, "humble")
    path.write_text('[ros]\ndistro = "iron"\n')
    with pytest.raises(ConfigError, match=r"ros\.distro: 'iron' is not auto, humble or jazzy"):
        load_ros_config(path)


def test_a_bad_ros_domain_id_is_a_config_error(monkeypatch):
    from tracklens.app.config import ConfigError, load_ros_config

    monkeypatch.setenv("ROS_DOMAIN_ID", "seven")
    with pytest.raises(ConfigError, match="ROS_DOMAIN_ID must be a non-negative integer"):
        load_ros_config(None)


def test_a_namespaced_robots_publishers_are_found_under_its_namespace(monkeypatch):
    """With `[ros] namespace`, the needed topics are looked for under it: a robot publishing
    /bot1/odom and /bot1/camera/image_raw/compressed was told to publish neither."""
    monkeypatch.setenv("ROS_DOMAIN_ID", "7")
    endpoint = free_endpoint()
    router = zenoh.open(session_config(mode="router", listen=[endpoint]))
    published = [
        ("/bot1/camera/image_raw/compressed", "sensor_msgs::msg::dds_::CompressedImage_"),
        ("/bot1/odom", "nav_msgs::msg::dds_::Odometry_"),
    ]
    entities = [Entity(7, "bb", 0, 0, NODE, "cam", namespace="/bot1")] + [
        Entity(7, "bb", 0, k + 1, PUBLISHER, "cam", namespace="/bot1", topic=topic,
               ros_type=ros_type, type_hash="RIHS01_" + "0" * 64)
        for k, (topic, ros_type) in enumerate(published)
    ]  # fmt: skip
    tokens = [router.liveliness().declare_token(e.keyexpr) for e in entities]
    ros = RosConfig(key_style="rmw_zenoh", distro="auto", namespace="bot1")
    link = ZenohLink.open(session_config(mode="client", connect=[endpoint]), ros.keys(), "t-2")
    try:
        events = ZenohSource(link, Ros2Codec(), ros=ros).read_graph()
    finally:
        link.close()
        for token in tokens:
            token.undeclare()
        router.close()
    assert any("ROS nodes on domain 7" in t for _, t in events), events
    assert not any("no publisher" in t for _, t in events), events
