"""ROS 2 CDR codecs, bad input: each kind a DecodeError that names it, random and cut payloads
only ever that, a JPEG decoded as sent (its EXIF orientation ignored), and what costs more than
a robot's messages do (a JPEG of thousands of scans, a scan longer than a laser gives) refused
before it is decoded."""

from __future__ import annotations

import contextlib
import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tracklens.app.health import decode_fault_kind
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
    Ros2Codec,
)
from tracklens.drivers.ros2.types import (
    COMPRESSED_IMAGE,
    IMAGE,
    JOINT_STATE,
    LASER_SCAN,
    ODOMETRY,
    TWIST,
    TYPESTORE,
)

from tests.ros2_samples import STAMP, T, cdr, compressed, header, rosbags_decode, sample_image

# -- bad input ------------------------------------------------------------------------------------


def jpeg_bytes() -> bytes:
    ok, jpeg = cv2.imencode(".jpg", sample_image())
    assert ok
    return jpeg.tobytes()


def raw_image(**overrides) -> bytes:
    fields = dict(header=header(), height=2, width=3, encoding="bgr8", is_bigendian=0, step=9)
    fields["data"] = np.zeros(18, np.uint8)
    fields.update(overrides)
    return cdr(T[IMAGE](**fields), IMAGE)


@pytest.mark.parametrize(
    ("data", "ros_type", "problem"),
    [
        (b"", IMAGE, "empty payload"),
        (b"", COMPRESSED_IMAGE, "empty payload"),
        (b"\x00\x01\x00\x00\x01", IMAGE, "not valid CDR"),
        (compressed(jpeg_bytes()[: len(jpeg_bytes()) // 2]), COMPRESSED_IMAGE, "corrupt JPEG"),
        (
            compressed(b"\xff\xd8" + bytes(100) + b"\xff\xd9"),
            COMPRESSED_IMAGE,
            "corrupt image header",
        ),
        (compressed(b"GIF89a"), COMPRESSED_IMAGE, "corrupt JPEG"),
        (compressed(jpeg_bytes(), "theora"), COMPRESSED_IMAGE, "unsupported format 'theora'"),
        (raw_image(data=np.zeros(17, np.uint8)), IMAGE, "17 bytes"),
        (raw_image(step=8), IMAGE, "step 8 < width 3"),
        (raw_image(encoding="yuv422"), IMAGE, "unsupported encoding 'yuv422'"),
        (raw_image(height=0, data=np.zeros(0, np.uint8)), IMAGE, "empty image"),
        (raw_image(), TWIST, "is not sensor_msgs/msg/Image"),
    ],
)
def test_bad_images(data, ros_type, problem):
    with pytest.raises(DecodeError, match=problem):
        codec.decode_image(data, ros_type, "ball")


def odometry_with(**position) -> bytes:
    msg = rosbags_decode(codec.encode_odometry(Odometry(STAMP, 0, 0, 0, 0, 0, 0)), ODOMETRY)
    for name, value in position.items():
        if name in ("x", "y"):
            setattr(msg.pose.pose.position, name, value)
        elif name == "vx":
            msg.twist.twist.linear.x = value
        elif name == "qw":
            msg.pose.pose.orientation.w = value
    return cdr(msg, ODOMETRY)


@pytest.mark.parametrize(
    ("fields", "problem"),
    [
        ({"x": math.nan}, "non-finite x=nan"),
        ({"y": math.inf}, "non-finite y=inf"),
        ({"vx": -math.inf}, "non-finite vx=-inf"),
        ({"qw": 0.0}, "zero norm"),
    ],
)
def test_bad_odometry(fields, problem):
    with pytest.raises(DecodeError, match=problem):
        codec.decode_odometry(odometry_with(**fields))


def test_laser_scan_whose_length_disagrees_with_its_angles():
    msg = rosbags_decode(
        codec.encode_laser_scan(LaserScan(STAMP, -1, 0.5, np.ones(5), 8)), LASER_SCAN
    )
    msg.angle_max = 2.0  # 7 ranges by the angles, 5 sent
    with pytest.raises(DecodeError, match=r"5 ranges but .* give 7"):
        codec.decode_laser_scan(cdr(msg, LASER_SCAN))
    msg.angle_max, msg.angle_increment = 1.0, 0.0
    with pytest.raises(DecodeError, match="angle_increment is 0"):
        codec.decode_laser_scan(cdr(msg, LASER_SCAN))


def test_bad_joint_states_and_twist():
    js = rosbags_decode(
        codec.encode_pan_tilt_commands(STAMP, [PanTiltCommand(0, "left", 0, 0)]), JOINT_STATE
    )
    js.name = ["left_pan"]
    js.position = np.array([0.1])
    assert codec.decode_pan_tilt_states(cdr(js, JOINT_STATE)) == []  # no pair: no reading
    # a robot's other joints on the topic ("lidar_pan" with no tilt refused every reading)
    js.name = ["left_pan", "left_tilt", "lidar_pan", "wheel"]
    js.position = np.array([0.1, 0.2, 0.3, 0.4])
    assert codec.decode_pan_tilt_states(cdr(js, JOINT_STATE)) == [
        PanTiltState(STAMP, "left", 0.1, 0.2)
    ]
    js.name = ["left_pan", "left_tilt", "left_pan"]
    js.position = np.array([0.1, 0.2, 1.5])
    with pytest.raises(DecodeError, match="joints named twice: left_pan"):
        codec.decode_pan_tilt_states(cdr(js, JOINT_STATE))
    js.name = [f"joint_{k}" for k in range(20_000)]
    js.position = np.zeros(20_000)
    with pytest.raises(DecodeError, match=r"bytes, more than a robot's joints \(65536 at most\)"):
        codec.decode_pan_tilt_states(cdr(js, JOINT_STATE))
    js.name = ["left_pan"]
    js.position = np.array([0.1, 0.2])
    with pytest.raises(DecodeError, match="1 names but 2 positions"):
        codec.decode_pan_tilt_states(cdr(js, JOINT_STATE))
    nan_cmd = codec.encode_pan_tilt_commands(STAMP, [PanTiltCommand(0, "left", math.nan, 0)])
    with pytest.raises(DecodeError, match="non-finite left_pan=nan"):
        codec.decode_pan_tilt_commands(nan_cmd)
    with pytest.raises(DecodeError, match="non-finite angular_z=nan"):
        codec.decode_twist(codec.encode_twist(VelocityCommand(0, 0, 0, math.nan)), 0)


DECODERS = [
    lambda d: codec.decode_image(d, IMAGE, "ball"),
    lambda d: codec.decode_image(d, COMPRESSED_IMAGE, "ball"),
    codec.decode_odometry,
    codec.decode_laser_scan,
    lambda d: codec.decode_twist(d, 0),
    codec.decode_pan_tilt_commands,
    codec.decode_pan_tilt_states,
]
VALID = [
    raw_image(),
    compressed(jpeg_bytes()),
    codec.encode_odometry(Odometry(STAMP, 1, 2, 3, 4, 5, 6)),
    codec.encode_laser_scan(LaserScan(STAMP, -1, 0.1, np.ones(21), 5)),
    codec.encode_twist(VelocityCommand(STAMP, 1, 2, 3)),
    codec.encode_pan_tilt_commands(STAMP, [PanTiltCommand(STAMP, "left", 0.1, 0.2)]),
    codec.encode_pan_tilt_states(STAMP, [PanTiltState(STAMP, "right", 0.1, 0.2, ok=False)]),
]


@settings(max_examples=150, deadline=None)
@given(
    which=st.integers(0, len(DECODERS) - 1), cdr_header=st.booleans(), data=st.binary(max_size=200)
)
def test_fuzz_random_bytes_raise_only_decode_error(which, cdr_header, data):
    with contextlib.suppress(DecodeError):
        DECODERS[which]((b"\x00\x01\x00\x00" if cdr_header else b"") + data)


@settings(max_examples=150, deadline=None)
@given(which=st.integers(0, len(DECODERS) - 1), cut=st.floats(0, 1, exclude_max=True))
def test_fuzz_truncated_payloads_raise_only_decode_error(which, cut):
    valid = VALID[which]
    DECODERS[which](valid)  # the whole payload decodes
    with contextlib.suppress(DecodeError):
        DECODERS[which](valid[: int(len(valid) * cut)])


@pytest.mark.parametrize("orientation", [3, 6, 8])
def test_a_jpeg_s_exif_orientation_does_not_turn_the_frame(orientation):
    """OpenCV turned a frame by its EXIF orientation: 3 kept its size, so it passed every size
    check with the ball's bearing flipped."""
    import io

    from PIL import Image as PilImage

    image = np.zeros((48, 64, 3), np.uint8)
    image[5:15, 5:15] = (0, 0, 255)  # red, top left
    exif = PilImage.Exif()
    exif[0x0112] = orientation
    jpeg = io.BytesIO()
    PilImage.fromarray(image[:, :, ::-1]).save(jpeg, "JPEG", exif=exif, quality=95)
    T = TYPESTORE.types
    stamp = T["builtin_interfaces/msg/Time"](sec=1, nanosec=0)
    header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="")
    data = np.frombuffer(jpeg.getvalue(), np.uint8)
    msg = T[COMPRESSED_IMAGE](header=header, format="jpeg", data=data)
    frame = codec.decode_image(cdr(msg, COMPRESSED_IMAGE), COMPRESSED_IMAGE, "ball")
    assert frame.image.shape == (48, 64, 3)
    ys, xs = np.nonzero(frame.image[:, :, 2] > 128)
    assert xs.mean() < 20 and ys.mean() < 20


def test_a_jpeg_of_thousands_of_scans_is_refused_before_it_is_decoded():
    """20,000 empty scans (262 kB) held the decode thread, which every topic shares, 0.5-1.6 s."""
    frame = CameraFrame(STAMP, "ball", sample_image())
    raw = Ros2Codec().encode(frame)[0]
    msg = rosbags_decode(raw.data, COMPRESSED_IMAGE)
    jpeg = bytes(msg.data)
    assert codec.decode_image(raw.data, COMPRESSED_IMAGE, "ball").image.shape == (48, 64, 3)
    empty_scan = b"\xff\xda\x00\x08\x01\x01\x00\x00\x3f\x00"  # SOS: one component, nothing coded
    msg.data = np.frombuffer(jpeg[:-2] + empty_scan * 100 + jpeg[-2:], np.uint8)
    with pytest.raises(DecodeError, match="corrupt JPEG of 101 scans") as refused:
        codec.decode_image(cdr(msg, COMPRESSED_IMAGE), COMPRESSED_IMAGE, "ball")
    assert decode_fault_kind(refused.value) == "corrupt image"


def test_a_scan_of_more_ranges_than_a_laser_gives_is_refused():
    """10 million ranges held the loop 2.3 s and took 811 MiB."""
    n = codec.MAX_SCAN_RANGES + 1
    scan = LaserScan(STAMP, -1.0, 2.0 / (n - 1), np.ones(n), 30.0)
    data = codec.encode_laser_scan(scan)
    with pytest.raises(DecodeError, match="16385 ranges, more than a laser's 16384"):
        codec.decode_laser_scan(data)
    ok = LaserScan(STAMP, -1.0, 2.0 / 1080, np.ones(1081), 30.0)
    assert len(codec.decode_laser_scan(codec.encode_laser_scan(ok)).ranges) == 1081


@pytest.mark.parametrize("padding", [4, 61, 4096])
def test_a_jpeg_padded_after_its_end_marker_decodes(padding: int) -> None:
    """Hardware encoders pad a frame after its end marker (ESP32 and ArduCAM cameras with zeros
    to the end of their buffer); a frame cut short and padded so is still corrupt."""
    whole = codec.decode_image(compressed(jpeg_bytes()), COMPRESSED_IMAGE, "ball").image
    padded = compressed(jpeg_bytes() + bytes(padding))
    assert np.array_equal(codec.decode_image(padded, COMPRESSED_IMAGE, "ball").image, whole)
    cut = compressed(jpeg_bytes()[: len(jpeg_bytes()) // 2] + bytes(padding))
    with pytest.raises(DecodeError, match="corrupt JPEG"):
        codec.decode_image(cut, COMPRESSED_IMAGE, "ball")
