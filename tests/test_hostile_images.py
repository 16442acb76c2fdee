"""Hostile images: decompression bombs, and decoders that fail in ways nobody expected.

An image's size is read from its header and refused before a pixel is decoded; every decoder
error is a counted fault, never an exception in a zenoh callback."""

from __future__ import annotations

import resource
import struct
import time
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.app import health as h
from tracklens.app.health import Health
from tracklens.app.sources.zenoh import decoded
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.ros2.codec import DecodeError, decode_image, encode_image
from tracklens.drivers.ros2.image_limits import HARD_MAX_PIXELS, ImageLimits
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.ros2.types import COMPRESSED_IMAGE, IMAGE, TYPESTORE

from tests.net import connect_attacker, free_endpoint, kill_and_reap, tracklens, wait_for_line

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)

_T = TYPESTORE.types


def jpeg_bomb(width: int, height: int) -> bytes:
    """A small JPEG whose header claims width x height (its SOF0 rewritten)."""
    _ok, jpeg = cv2.imencode(".jpg", np.zeros((8, 8, 3), np.uint8))
    data = bytearray(jpeg.tobytes())
    sof = data.index(b"\xff\xc0")
    data[sof + 5 : sof + 9] = struct.pack(">HH", height, width)
    return bytes(data)


def png_bomb(width: int, height: int) -> bytes:
    _ok, png = cv2.imencode(".png", np.zeros((8, 8, 3), np.uint8))
    data = bytearray(png.tobytes())
    data[16:24] = struct.pack(">II", width, height)  # IHDR, and its CRC to agree
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])))
    return bytes(data)


def compressed(data: bytes, fmt: str = "jpeg", stamp_s: int = 1) -> bytes:
    header = _T["std_msgs/msg/Header"](
        stamp=_T["builtin_interfaces/msg/Time"](sec=stamp_s, nanosec=0), frame_id=""
    )
    msg = _T[COMPRESSED_IMAGE](header=header, format=fmt, data=np.frombuffer(data, np.uint8))
    return bytes(TYPESTORE.serialize_cdr(msg, COMPRESSED_IMAGE))


def max_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


@pytest.mark.parametrize("side", [20000, 30000, 60000])
def test_a_jpeg_bomb_is_refused_from_its_header_without_decoding(side: int):
    before = max_rss_mb()
    start = time.perf_counter()
    with pytest.raises(DecodeError, match=f"image too large.*{side}x{side}|image too large"):
        decode_image(compressed(jpeg_bomb(side, side)), COMPRESSED_IMAGE, "ball")
    assert time.perf_counter() - start < 5  # generous: it must not decode 400 Mpx
    assert max_rss_mb() - before < 300  # the bound; decoding 20000x20000 takes 1.2 GB


def test_a_png_bomb_is_refused_and_a_camera_gets_its_configured_size_with_a_margin():
    with pytest.raises(DecodeError, match="image too large"):
        decode_image(compressed(png_bomb(20000, 20000), "png"), COMPRESSED_IMAGE, "ball")
    limits = ImageLimits.for_camera(640, 480)
    assert (limits.max_width, limits.max_height) == (1280, 960)
    assert ImageLimits.for_camera(100000, 100000).max_pixels == HARD_MAX_PIXELS
    frame = CameraFrame(1, "ball", np.zeros((1000, 1300, 3), np.uint8))
    for data, ros_type in (
        (encode_image(frame), COMPRESSED_IMAGE),
        (encode_image(frame, compressed=False), IMAGE),
    ):
        with pytest.raises(DecodeError, match="image too large: 1300x1000 claimed, the limit is"):
            decode_image(data, ros_type, "ball", limits)
        assert decode_image(data, ros_type, "ball").image.shape == (1000, 1300, 3)  # hard limits


def test_a_corrupt_header_is_a_corrupt_image_fault():
    data = b"\xff\xd8" + b"\x00" * 100 + b"\xff\xd9"
    with pytest.raises(DecodeError, match="corrupt image header") as e:
        decode_image(compressed(data), COMPRESSED_IMAGE, "ball")
    assert h.decode_fault_kind(e.value) == h.CORRUPT_IMAGE


def test_every_decoder_error_is_a_counted_fault_not_an_exception(monkeypatch):
    codec = Ros2Codec()
    health = Health()
    raws = [
        RawMessage("camera/image_raw/compressed", COMPRESSED_IMAGE, 1, compressed(jpeg_bomb(9, 9)))
    ]
    monkeypatch.setattr(cv2, "imdecode", _raise_cv2_error)
    out = list(decoded(raws, codec, health))
    assert len(out) == 1 and "does not decode" in out[0].text
    monkeypatch.setattr(codec, "decode", _raise_anything)
    out = list(decoded(raws, codec, health))
    assert "bad sample: boom" in out[0].text
    assert health.fault_count("camera/image_raw/compressed", h.CORRUPT_IMAGE) == 1
    assert health.fault_count("camera/image_raw/compressed", h.DECODE_ERROR) == 1


def _raise_cv2_error(*_args):
    raise cv2.error("OpenCV(5.0) error: (-215:Assertion failed) in function 'imdecode_'")


def _raise_anything(_raw):
    raise RuntimeError("boom")


@pytest.mark.slow
def test_over_loopback_a_bomb_is_refused_and_counted_and_the_run_reaches_its_frames(
    tmp_path: Path,
):
    endpoint = free_endpoint()
    robot = tracklens("sim-robot", "--scenario", "exp1", "--listen", endpoint, cwd=tmp_path)
    tracker = tracklens(
        "run", "--source", "zenoh", "--zenoh-connect", endpoint, "--no-rerun", "--frames", "90",
        cwd=tmp_path,
    )  # fmt: skip
    attacker = None
    try:
        attacker = connect_attacker(endpoint)
        wait_for_line(tracker, "running zenoh", stream="stdout")
        time.sleep(1.0)  # it subscribes as its loop starts
        for side in (20000, 60000):
            stamp_s = time.time_ns() // 10**9
            attacker.publish(
                RawMessage(
                    "camera/image_raw/compressed",
                    COMPRESSED_IMAGE,
                    0,
                    compressed(jpeg_bomb(side, side), stamp_s=stamp_s),
                )
            )
            time.sleep(0.1)
        out, err = tracker.communicate(timeout=90)
    finally:
        if attacker is not None:
            attacker.close()
        kill_and_reap(robot, tracker)
    assert tracker.returncode == 0, err
    assert "90 frames from zenoh" in out, out
    # each bomb is refused, or replaced unread by the robot's next frame (newest wins, counted)
    assert "x image too large on camera/image_raw/compressed" in out, out


def test_decoding_is_off_the_callback_thread_newest_image_wins_order_kept():
    import threading

    from tracklens.app.sources.decode_worker import DecodeWorker

    release = threading.Event()
    handled: list[tuple[str, int]] = []

    def slow(raw: RawMessage) -> None:
        release.wait(5)  # a decode that takes long
        handled.append((raw.topic, raw.stamp_ns))

    worker = DecodeWorker(slow)
    start = time.perf_counter()
    image = "camera/image_raw/compressed"
    worker.submit(RawMessage(image, COMPRESSED_IMAGE, 0, b""))  # taken at once, held in `slow`
    time.sleep(0.1)
    for i in range(1, 4):
        worker.submit(RawMessage(image, COMPRESSED_IMAGE, i, b""))
        worker.submit(RawMessage("odom", "nav_msgs/msg/Odometry", 10 + i, b""))
    assert time.perf_counter() - start < 1.0  # submit never waits for a decode
    release.set()
    deadline = time.monotonic() + 5
    while len(handled) < 5 and time.monotonic() < deadline:
        time.sleep(0.01)
    worker.close()
    assert handled == [(image, 0), ("odom", 11), ("odom", 12), (image, 3), ("odom", 13)]
    assert worker.dropped == {image: 2}
