"""The ROS 2 message types tracklens speaks, and the one typestore that (de)serializes them.

The typestore is rosbags' ROS 2 Jazzy store: Jazzy is the LTS that rmw_zenoh ships binaries for
(and whose keys carry RIHS01 type hashes, which Humble has not), and the six messages used here
have the same definitions, so the same CDR bytes and the same RIHS01 hashes, from Humble to
Lyrical: a Humble robot behind zenoh-bridge-ros2dds decodes the same.
"""

from __future__ import annotations

from functools import cache

from rosbags.typesys import Stores, get_typestore

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"
ODOMETRY = "nav_msgs/msg/Odometry"
LASER_SCAN = "sensor_msgs/msg/LaserScan"
TWIST = "geometry_msgs/msg/Twist"
JOINT_STATE = "sensor_msgs/msg/JointState"

ROS_DISTRO = "jazzy"
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def _known(ros_type: str) -> str:
    if ros_type not in TYPESTORE.fielddefs:
        raise ValueError(f"unknown ROS 2 message type {ros_type!r} (not in the {ROS_DISTRO} store)")
    return ros_type


@cache
def msgdef(ros_type: str) -> str:
    """The ``ros2msg`` schema text for ``ros_type``: its .msg definition followed by each
    dependency's, separated by a line of 80 ``=`` and ``MSG: pkg/Type``, as rosbag2 writes it."""
    text, _md5 = TYPESTORE.generate_msgdef(_known(ros_type), ros_version=2)
    return text


@cache
def type_hash(ros_type: str) -> str:
    """The REP 2011 type hash, ``RIHS01_<64 hex>``, that rmw_zenoh puts in its keys."""
    return TYPESTORE.hash_rihs01(_known(ros_type))


def normalize_type(ros_type: str) -> str:
    """``pkg/msg/Type`` from ``pkg/msg/Type``, ``pkg/Type`` (ROS 1 style) or the DDS name
    ``pkg::msg::dds_::Type_``."""
    name = ros_type.strip()
    if "::" in name:
        parts = [p for p in name.split("::") if p != "dds_"]
        if len(parts) == 3 and parts[2].endswith("_"):
            return f"{parts[0]}/{parts[1]}/{parts[2][:-1]}"
        return name
    parts = name.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name
