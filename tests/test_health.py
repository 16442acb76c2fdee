"""The health summary (counts, when a fault is told, the summary printed and logged to Rerun),
the input checks one by one, and the CSV file that keeps whole rows on a disk error."""

from __future__ import annotations

import dataclasses
import io
import math
import os
from pathlib import Path

import numpy as np
import pytest
from tracklens.app import health as h
from tracklens.app.cli import main
from tracklens.app.health import Health, decode_fault_kind
from tracklens.app.outputs.disk_guard import GuardedFile
from tracklens.app.sources.checks import LENGTH_VOTES, InputChecks
from tracklens.app.sources.live import LinkEvent
from tracklens.drivers.messages import CameraFrame, LaserScan, Odometry, PanTiltState
from tracklens.drivers.ros2 import codec
from tracklens.drivers.ros2.codec import DecodeError
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.ros2.types import IMAGE, TYPESTORE
from tracklens.pipelines.follow.pantilt import Limits

from bench.faults import Fault, FaultInjector
from tests.rrd import Recording


def test_a_fault_is_told_at_once_then_at_10_100_1000_and_always_counted():
    health = Health()
    told = [(n, health.fault("odom", h.NON_FINITE, "x=nan")) for n in range(1, 1001)]
    said = [(n, text) for n, text in told if text is not None]
    assert said == [
        (1, "non-finite values on odom: x=nan"),
        (10, "non-finite values on odom: 10 so far"),
        (100, "non-finite values on odom: 100 so far"),
        (1000, "non-finite values on odom: 1000 so far"),
    ]
    assert health.fault("scan", h.NON_FINITE) == "non-finite values on scan"  # its own count
    assert health.fault_count("odom", h.NON_FINITE) == 1000 and health.total_faults() == 1001


def test_the_summary_has_a_line_per_stream_and_kind_and_the_longest_stop():
    health = Health()
    health.fault("odom", h.EMPTY_MESSAGE)
    health.fault("odom", h.EMPTY_MESSAGE)
    health.stale_stop("frame/ball", 12_000_000)
    health.stale_stop("frame/ball", 31_000_000)
    health.recovered("frame/ball")
    health.loss("frame/ball", "dropped", 7)
    health.loss("rerun", "log items dropped", 0)  # nothing lost: no line
    assert health.lines() == [
        "2 x empty message on odom",
        "2 x stopped: frame/ball went stale",
        "longest from an input going stale to the stop: 31 ms",
        "1 x recovered: frame/ball came back",
        "7 x dropped: frame/ball",
    ]
    out = io.StringIO()
    health.print_to(out)
    assert out.getvalue().splitlines()[0] == "tracklens: health: 5 entries to check"


@pytest.mark.slow
def test_a_run_prints_its_health_and_logs_it_to_rerun(tmp_path, capsys):
    save = tmp_path / "r.rrd"
    assert main(["run", "--frames", "20", "--save", str(save)]) == 0
    assert "tracklens: health: no faults" in capsys.readouterr().out
    texts = Recording(save).values("events", "TextLog:text")
    assert ["health: no faults"] in texts


@pytest.mark.parametrize(
    ("raw", "kind"),
    [
        (RawMessage("odom", "nav_msgs/msg/Odometry", 0, b""), h.EMPTY_MESSAGE),
        (RawMessage("odom", "std_msgs/msg/String", 0, b"\x00\x01"), h.WRONG_TYPE),
        (RawMessage("odom", "nav_msgs/msg/Odometry", 0, b"\x00\x01\x00\x00abc"), h.DECODE_ERROR),
        (
            RawMessage(
                "odom",
                "nav_msgs/msg/Odometry",
                0,
                codec.encode_odometry(Odometry(0, math.nan, 0, 0, 0, 0, 0)),
            ),
            h.NON_FINITE,
        ),
    ],
)
def test_decode_errors_are_sorted_by_kind(raw, kind):
    with pytest.raises(DecodeError) as error:
        Ros2Codec().decode(raw)
    assert decode_fault_kind(error.value) == kind


def test_a_wrong_encoding_a_wrong_size_and_a_corrupt_jpeg_are_told_apart():
    frame = CameraFrame(0, "ball", np.zeros((4, 4, 3), np.uint8))
    (jpeg,) = Ros2Codec().encode(frame)
    (corrupt,) = FaultInjector([Fault("corrupt_jpeg", jpeg.topic, 0.0)]).apply(jpeg)
    image = TYPESTORE.deserialize_cdr(codec.encode_image(frame, compressed=False), IMAGE)
    yuv = dataclasses.replace(image, encoding="yuv422")
    short = dataclasses.replace(image, data=image.data[:-3])
    cases = [
        (corrupt, h.CORRUPT_IMAGE),
        (RawMessage("camera/image_raw", IMAGE, 0, _cdr(yuv)), h.WRONG_ENCODING),
        (RawMessage("camera/image_raw", IMAGE, 0, _cdr(short)), h.WRONG_SIZE),
    ]
    for raw, kind in cases:
        with pytest.raises(DecodeError) as error:
            Ros2Codec().decode(raw)
        assert decode_fault_kind(error.value) == kind, error.value


def _cdr(message) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(message, IMAGE))


def scan(stamp: int, ranges) -> LaserScan:
    return LaserScan(stamp, -1.0, 0.01, np.asarray(ranges, dtype=float), 30.0)


HEADS = {"left": Limits(math.radians(-100), math.radians(100), math.radians(-25), math.radians(25))}


@pytest.mark.parametrize(
    ("message", "kind"),
    [
        (Odometry(20, 0, 0, 0, 0, 0, math.inf), h.NON_FINITE),
        (Odometry(20, 1e160, 0, 0, 0, 0, 0), h.OUT_OF_BOUNDS),  # finite, but overflows the KF
        (Odometry(20, 0, 0, 0, 0, 0, 1e3), h.OUT_OF_BOUNDS),
        (Odometry(10, 0, 0, 0, 0, 0, 0), h.TIME_REPEATED),
        (Odometry(5, 0, 0, 0, 0, 0, 0), h.TIME_BACKWARDS),
        (scan(20, [math.inf] * 181), h.SCAN_NO_RETURNS),
        (scan(20, [math.nan] * 181), h.SCAN_NO_RETURNS),
        (scan(20, [0.0] * 181), h.SCAN_NO_RETURNS),  # none is an echo: not "all clear"
        (scan(20, [30.0] * 180 + [-1.0]), h.SCAN_NO_RETURNS),
        (LaserScan(20, -1.0, 0.01, np.ones(181), 0.0), h.SCAN_NO_RETURNS),  # range_max 0
        (scan(20, [1.0] * 180), h.SCAN_WRONG_LENGTH),
        (scan(20, []), h.EMPTY_MESSAGE),
        (CameraFrame(20, "ball", np.zeros((0, 0, 3), np.uint8)), h.EMPTY_MESSAGE),
        (CameraFrame(20, "ball", np.zeros((48, 64), np.uint8)), h.WRONG_ENCODING),
        (CameraFrame(20, "ball", np.zeros((48, 64, 3), np.float32)), h.WRONG_ENCODING),
        (CameraFrame(20, "ball", np.zeros((24, 64, 3), np.uint8)), h.WRONG_SIZE),
        (PanTiltState(20, "left", math.nan, 0.0), h.NON_FINITE),
        (PanTiltState(20, "left", 100.0, 0.0), h.OUT_OF_BOUNDS),  # spun the follower at full rate
        (PanTiltState(20, "left", 0.0, 1e300), h.OUT_OF_BOUNDS),
    ],
)
def test_each_bad_input_is_caught_named_and_the_good_ones_pass(message, kind):
    health = Health()
    checks = InputChecks(health, frame_sizes={"ball": (64, 48)}, head_limits=HEADS)
    good = [
        Odometry(10, 0, 0, 0, 0, 0, 0),
        scan(10, [1.0] * 181),
        CameraFrame(10, "ball", np.zeros((48, 64, 3), np.uint8)),
        PanTiltState(10, "left", 0.0, 0.0),
    ]
    assert [checks.admit(m) for m in good] == good
    event = checks.admit(message)
    assert isinstance(event, LinkEvent) and event.level == "WARN"
    assert event.text.startswith(f"{kind} on ")
    assert health.total_faults() == 1 and next(iter(health.faults))[1] == kind
    assert checks.admit(message) is None  # counted again, but not told twice
    assert health.total_faults() == 2


def test_a_bad_first_scan_does_not_set_the_laser_s_length_for_good():
    """A first scan of 1 range (a rogue publisher's) made every real scan the wrong length;
    LENGTH_VOTES real scans in a row make theirs the laser's, and a lone odd one does not."""
    health = Health()
    checks = InputChecks(health)
    first = scan(1, [1.0])
    assert checks.admit(first) is first  # admitted: it sets the length
    real = [scan(10 + k, [2.0] * 181) for k in range(LENGTH_VOTES)]
    for message in real[:-1]:
        assert not isinstance(checks.admit(message), LaserScan)
    assert checks.admit(real[-1]) is real[-1]
    assert [e.text for e in checks.events] == [
        f"LaserScan: {LENGTH_VOTES} scans in a row of 181 ranges: now its length (was 1)"
    ]
    assert health.fault_count("LaserScan", h.SCAN_WRONG_LENGTH) == LENGTH_VOTES - 1
    odd = [scan(100, [1.0]), scan(101, [2.0] * 181), scan(102, [1.0])]
    admitted = [checks.admit(m) for m in odd]
    assert admitted[1] is odd[1] and not isinstance(admitted[2], LaserScan)


def test_a_head_a_little_past_its_limits_still_reads():
    checks = InputChecks(Health(), head_limits=HEADS)
    past = PanTiltState(1, "left", math.radians(105.0), math.radians(-30.0))
    assert checks.admit(past) is past  # within the 10 degree margin
    other = PanTiltState(2, "top", 100.0, 0.0)
    assert checks.admit(other) is other  # no limits configured for it


def test_a_first_frame_sets_no_size_for_the_frames_after_it():
    """A rogue first frame of 2x2 made every real frame "wrong size": the camera blinded."""
    checks = InputChecks(Health())
    frames = [CameraFrame(1, "ball", np.zeros((2, 2, 3), np.uint8))]
    frames += [CameraFrame(t, "ball", np.zeros((48, 64, 3), np.uint8)) for t in (2, 3)]
    assert [checks.admit(f) for f in frames] == frames  # the ball run checks its own camera


def test_a_failed_pan_tilt_camera_and_the_configured_size_are_not_faults_of_their_own():
    checks = InputChecks(Health(), frame_sizes={"left": (64, 48)})
    failed = PanTiltState(1, "left", math.nan, math.nan, ok=False)
    assert checks.admit(failed) is failed  # a failure the follower handles, not bad data
    first = CameraFrame(1, "left", np.zeros((24, 32, 3), np.uint8))
    assert isinstance(checks.admit(first), LinkEvent)  # not the configured 64x48


def test_a_guarded_file_keeps_whole_writes_and_drops_the_rest(tmp_path):
    errors: list[OSError] = []
    path = tmp_path / "t.csv"
    f = GuardedFile(path, errors.append)
    f.write("a,b\n")
    f.write("1,2\n")
    os.close(f._file.fileno())  # the disk goes away under it
    assert f.write("3,4\n") == 0 and f.write("5,6\n") == 0
    f.close()
    assert path.read_text() == "a,b\n1,2\n"
    assert len(errors) == 1 and f.lost == 2


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_a_guarded_file_on_a_full_disk_reports_once():
    errors: list[OSError] = []
    f = GuardedFile(Path("/dev/full"), errors.append)
    for _ in range(5):
        f.write("row\n")
    f.close()
    assert [e.errno for e in errors] == [28] and f.lost == 5
