"""MCAP recording and replay of raw ROS 2 messages; ROS 2 bag folders and ROS 1 bags replay too."""

from __future__ import annotations

import dataclasses
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import SeekingReader, make_reader
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore
from tracklens.drivers.messages import (
    LaserScan,
    Odometry,
    PanTiltCommand,
    PanTiltState,
    VelocityCommand,
)
from tracklens.drivers.recording import (
    McapRecorder,
    RecordingError,
    SkippedPart,
    read_recording,
    recording_summary,
)
from tracklens.drivers.recording.reader import MAX_CHUNK_BYTES
from tracklens.drivers.ros2 import codec
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.ros2.types import ODOMETRY, TYPESTORE, msgdef
from tracklens.drivers.sim import BallSimulator, BallTruth


@pytest.fixture(scope="module")
def sim_raws() -> list[RawMessage]:
    """One second of the exp1 simulator through Ros2Codec, plus a laser scan, a velocity command
    and pan/tilt messages at every odometry stamp: every message type, a few hundred messages."""
    ros = Ros2Codec()
    raws = []
    for m in BallSimulator("exp1").stream(duration_s=1):
        if isinstance(m, BallTruth):
            continue
        raws += ros.encode(m)
        if isinstance(m, Odometry):
            t = m.stamp_ns
            for extra in (
                LaserScan(t, -1.5, 0.01, np.linspace(0.2, 5.0, 301), 6.0),
                VelocityCommand(t, 0.2, 0.0, 0.1),
                PanTiltCommand(t, "left", 0.1, -0.1),
                PanTiltState(t, "right", 0.0, 0.2, ok=t % 2 == 0),
            ):
                raws += ros.encode(extra)
    return raws


def absolute(raws: list[RawMessage]) -> list[RawMessage]:
    """What a recording gives back: rosbag2's absolute topic names."""
    return [dataclasses.replace(r, topic="/" + r.topic.strip("/")) for r in raws]


@pytest.fixture(scope="module")
def recorded(sim_raws, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    with McapRecorder(path) as recorder:
        for raw in sim_raws:
            assert recorder.write(raw)
        assert recorder.counts()["/odom"] == 34
    assert recorder.bytes_written == path.stat().st_size
    return path


@pytest.mark.slow
def test_mcap_round_trip_same_topics_bytes_order(sim_raws, recorded):
    assert len(sim_raws) >= 200
    assert list(read_recording(recorded)) == absolute(sim_raws)
    summary = recording_summary(recorded)
    assert summary["complete"] and summary["message_count"] == len(sim_raws)
    assert summary["topics"]["/camera/image_raw/compressed"] == {
        "type": "sensor_msgs/msg/CompressedImage",
        "count": 30,
    }
    assert (summary["start_ns"], summary["end_ns"]) == (sim_raws[0].stamp_ns, sim_raws[-1].stamp_ns)


def test_mcap_reads_with_the_mcap_package_as_ros2_profile(sim_raws, recorded):
    with recorded.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        got = list(reader.iter_messages(log_time_order=False))
    assert len(got) == len(sim_raws)
    for (schema, channel, message), raw in zip(got, sim_raws, strict=True):
        assert (schema.encoding, channel.message_encoding) == ("ros2msg", "cdr")
        assert schema.name == raw.ros_type and schema.data.decode() == msgdef(raw.ros_type)
        assert (channel.topic, message.data, message.log_time) == (
            "/" + raw.topic,
            raw.data,
            raw.stamp_ns,
        )


def test_mcap_reads_with_rosbags(sim_raws, recorded):
    with AnyReader([recorded], default_typestore=TYPESTORE) as reader:
        rows = [
            (c.topic, c.msgtype, t, reader.deserialize(d, c.msgtype))
            for c, t, d in reader.messages()
        ]
    assert [(topic, ros_type) for topic, ros_type, _, _ in rows] == [
        ("/" + r.topic, r.ros_type) for r in sim_raws
    ]
    odometry = [msg for _, ros_type, _, msg in rows if ros_type == ODOMETRY]
    first = codec.decode_odometry(next(r.data for r in sim_raws if r.topic == "odom"))
    assert odometry[0].pose.pose.position.x == first.x


def test_truncated_mcap_yields_a_prefix_then_says_where_it_was_cut(sim_raws, recorded, tmp_path):
    data = recorded.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    got = []
    with pytest.raises(RecordingError, match=r"cut\.mcap: truncated .* of \d+; \d+ messages read"):
        got.extend(read_recording(cut))
    assert 0 < len(got) < len(sim_raws)
    assert got == absolute(sim_raws[: len(got)])
    summary = recording_summary(cut)
    assert not summary["complete"] and "truncated" in summary["problem"]
    assert summary["message_count"] == len(got)


def chunked(path: Path, log_times: list[int]) -> list[RawMessage]:
    """An MCAP of one 200-byte /odom message per log time, about four messages a chunk."""
    raws = [RawMessage("/odom", ODOMETRY, 0, bytes([k % 251]) * 200) for k in range(len(log_times))]
    with McapRecorder(path, chunk_size=800) as recorder:
        for raw, t in zip(raws, log_times, strict=True):
            recorder.write(raw, log_time_ns=t)
    return raws


def chunk_indexes(path: Path) -> list:
    with path.open("rb") as f:
        summary = SeekingReader(f).get_summary()
    assert summary is not None and len(summary.chunk_indexes) >= 4
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)


def damaged(path: Path, at: int, to: Path) -> Path:
    """A copy of ``path`` with 8 bytes from byte ``at`` on inverted."""
    data = bytearray(path.read_bytes())
    data[at : at + 8] = bytes(b ^ 0xFF for b in data[at : at + 8])
    to.write_bytes(bytes(data))
    return to


def test_overlapping_chunks_are_read_in_log_time_order_as_mcap_reads_them(tmp_path):
    rng = np.random.default_rng(3)
    path = tmp_path / "o.mcap"
    chunked(path, [int(t) for t in rng.integers(0, 40, size=30)])  # chunks overlap in time
    with path.open("rb") as f:
        expected = [bytes(m.data) for _, _, m in SeekingReader(f).iter_messages()]
    assert [r.data for r in read_recording(path)] == expected


def test_a_damaged_chunk_is_skipped_and_told_and_the_chunks_after_it_are_read(tmp_path):
    whole = tmp_path / "whole.mcap"
    raws = chunked(whole, list(range(0, 4000, 100)))
    second = chunk_indexes(whole)[1]
    path = damaged(whole, second.chunk_start_offset + second.chunk_length // 2, tmp_path / "d.mcap")
    got = list(read_recording(path))
    skipped = [g for g in got if isinstance(g, SkippedPart)]
    assert len(skipped) == 1 and skipped[0].stream == "/odom"
    assert f"the chunk at byte {second.chunk_start_offset} (/odom) is damaged" in skipped[0].problem
    assert "CRCValidationError" in skipped[0].problem
    messages = [g for g in got if isinstance(g, RawMessage)]
    lost = len(raws) - len(messages)
    assert 1 <= lost <= 6 and got.index(skipped[0]) > 0  # the first chunk came before it
    kept = [r.data for r in raws]
    first_lost = kept.index(messages[got.index(skipped[0])].data) - lost
    assert [m.data for m in messages] == kept[:first_lost] + kept[first_lost + lost :]


def test_a_damaged_chunk_in_a_cut_file_is_skipped_before_the_cut_is_told(tmp_path):
    whole = tmp_path / "whole.mcap"
    raws = chunked(whole, list(range(0, 4000, 100)))
    indexes = chunk_indexes(whole)
    second = indexes[1]
    data = damaged(whole, second.chunk_start_offset + second.chunk_length // 2, tmp_path / "x")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data.read_bytes()[: indexes[-1].chunk_start_offset + 10])
    got: list = []
    with pytest.raises(RecordingError, match=r"cut\.mcap: truncated"):
        got.extend(read_recording(cut))
    skipped = [g for g in got if isinstance(g, SkippedPart)]
    end = second.chunk_start_offset + second.chunk_length
    assert [s.problem.split(" (")[0] for s in skipped] == [
        f"{cut}: the chunk ending at byte {end} is damaged and was skipped, with its messages"
    ]
    messages = [g for g in got if isinstance(g, RawMessage)]
    assert len(raws) - 10 < len(messages) < len(raws)  # the chunks after the damage were read


def test_a_chunk_claiming_too_many_bytes_decompressed_is_skipped_unopened(tmp_path):
    whole = tmp_path / "whole.mcap"
    chunked(whole, list(range(0, 4000, 100)))
    first = chunk_indexes(whole)[0]
    data = bytearray(whole.read_bytes())
    size_at = first.chunk_start_offset + 1 + 8 + 8 + 8  # opcode, length, start and end times
    data[size_at : size_at + 8] = (MAX_CHUNK_BYTES + 1).to_bytes(8, "little")
    path = tmp_path / "bomb.mcap"
    path.write_bytes(bytes(data))
    got = list(read_recording(path))
    assert isinstance(got[0], SkippedPart)
    assert f"claims {MAX_CHUNK_BYTES + 1} bytes decompressed" in got[0].problem
    assert all(isinstance(g, RawMessage) for g in got[1:]) and len(got) > 30


@pytest.mark.parametrize("cut", [False, True], ids=["indexed", "cut"])
def test_a_message_on_a_channel_never_defined_is_skipped(tmp_path, cut):
    from mcap.writer import Writer

    path = tmp_path / "odd.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start("ros2", "test")
        schema = writer.register_schema(ODOMETRY, "ros2msg", b"")
        odom = writer.register_channel("/odom", "cdr", schema)
        for k, channel in enumerate([odom, 99, odom]):
            writer.add_message(channel, log_time=k, data=bytes([k]), publish_time=k)
        writer.finish()
    if cut:
        path.write_bytes(path.read_bytes()[:-30])
    got: list = []
    try:
        got.extend(read_recording(path))
    except RecordingError:
        assert cut
    assert [g.data for g in got if isinstance(g, RawMessage)] == [b"\x00", b"\x02"]
    (skipped,) = [g for g in got if isinstance(g, SkippedPart)]
    assert skipped.stream == str(path)
    assert "is on channel 99, which the file never defines, and was skipped" in skipped.problem


def test_unknown_topics_and_bytes_are_stored_as_given(tmp_path):
    path = tmp_path / "x.mcap"
    raws = [
        RawMessage("/chatter", "std_msgs/msg/String", 5, b"\x00\x01\x00\x00not really cdr"),
        RawMessage("/chatter", "std_msgs/msg/String", 3, b""),
    ]
    with McapRecorder(path, compression="zstd") as recorder:
        for raw in raws:
            recorder.write(raw)
        with pytest.raises(ValueError, match="'/chatter' is recorded as std_msgs/msg/String"):
            recorder.write(RawMessage("/chatter", "geometry_msgs/msg/Twist", 6, b""))
    assert list(read_recording(path)) == absolute([raws[1], raws[0]])  # log-time order
    assert Ros2Codec().decode(raws[0]) == []


def test_a_stamp_mcap_cannot_store_is_refused_and_the_file_stays_whole(tmp_path, sim_raws):
    """A stamp of -1 went into the open chunk (struct.error), broke it, and close() failed: the
    whole recording was lost."""
    path = tmp_path / "n.mcap"
    recorder = McapRecorder(path)
    assert recorder.write(sim_raws[0])
    for stamp, log_time in ((-1, None), (5, -5), (2**64, None)):
        with pytest.raises(ValueError, match="is not a time MCAP can store"):
            recorder.write(dataclasses.replace(sim_raws[1], stamp_ns=stamp), log_time_ns=log_time)
    assert recorder.write(sim_raws[2])
    recorder.close()
    assert recorder.refused == {"/" + sim_raws[1].topic.strip("/"): 3}
    assert list(read_recording(path)) == absolute([sim_raws[0], sim_raws[2]])


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_a_disk_that_fills_as_the_file_is_closed_is_an_error_kept_not_raised(sim_raws):
    recorder = McapRecorder(Path("/dev/full"))
    assert recorder.write(sim_raws[0])  # buffered: nothing has reached the disk yet
    recorder.close()
    assert recorder.closed and recorder.error is not None and recorder.error.errno == 28


def test_close_is_idempotent_and_later_writes_are_refused(tmp_path, sim_raws):
    path = tmp_path / "c.mcap"
    recorder = McapRecorder(path)
    recorder.write(sim_raws[0])
    recorder.close()
    recorder.close()
    assert recorder.closed and recorder.write(sim_raws[1]) is False
    assert list(read_recording(path)) == absolute(sim_raws[:1])


def test_close_from_a_signal_handler_that_interrupts_a_write(tmp_path, sim_raws):
    """SIGUSR1 arrives while write() is inside the MCAP writer: the handler's close() waits for
    that write, and the file is a complete MCAP holding every message written."""
    path = tmp_path / "sig.mcap"
    recorder = McapRecorder(path)
    writer = recorder._writer
    add_message = writer.add_message

    def add_message_then_signal(*args, **kwargs):
        signal.raise_signal(signal.SIGUSR1)  # the handler runs here, mid-write
        assert not recorder.closed  # the handler's close() waits for this write
        add_message(*args, **kwargs)

    previous = signal.signal(signal.SIGUSR1, lambda *_: recorder.close())
    try:
        recorder.write(sim_raws[0])
        writer.add_message = add_message_then_signal
        assert recorder.write(sim_raws[1])
    finally:
        signal.signal(signal.SIGUSR1, previous)
    assert recorder.closed and recorder.write(sim_raws[2]) is False
    assert list(read_recording(path)) == absolute(sim_raws[:2])
    assert recording_summary(path)["complete"]


def test_close_from_another_thread_while_writing(tmp_path, sim_raws):
    path = tmp_path / "t.mcap"
    recorder = McapRecorder(path, chunk_size=4096)
    written = []

    def keep_writing():
        for k, raw in enumerate(sim_raws * 5):
            if not recorder.write(raw, log_time_ns=k):
                return
            written.append(raw)

    thread = threading.Thread(target=keep_writing)
    thread.start()
    while len(written) < 50 and thread.is_alive():
        time.sleep(0.001)
    recorder.close()
    thread.join(timeout=10)
    assert not thread.is_alive()
    assert list(read_recording(path)) == absolute(written)


@pytest.mark.slow
@pytest.mark.parametrize("prefix", ["/", ""], ids=["absolute", "relative"])
@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_ros2_bag_folder_written_by_rosbags_replays(tmp_path, sim_raws, storage, prefix):
    bag = tmp_path / "bag"
    some = sim_raws[:40]
    with Writer2(bag, version=9, storage_plugin=storage) as writer:
        connections = {}
        for raw in some:
            topic = prefix + raw.topic
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, raw.ros_type, typestore=TYPESTORE)
            writer.write(connections[topic], raw.stamp_ns, raw.data)
    got = list(read_recording(bag))
    assert [(r.topic, r.ros_type, r.stamp_ns, r.data) for r in got] == [
        (prefix + r.topic, r.ros_type, r.stamp_ns, r.data) for r in some
    ]
    ros = Ros2Codec()
    assert [type(m).__name__ for r in got[:2] for m in ros.decode(r)] == ["Odometry", "LaserScan"]
    summary = recording_summary(bag)
    assert summary["format"] == "rosbag2" and summary["message_count"] == 40
    if storage == StoragePlugin.SQLITE3:  # the storage file alone, without its metadata.yaml
        assert list(read_recording(next(bag.glob("*.db3")))) == got
    assert (summary["start_ns"], summary["end_ns"]) == (some[0].stamp_ns, some[-1].stamp_ns)


def ros1_bag(path: Path) -> Path:
    store = get_typestore(Stores.ROS1_NOETIC)
    T = store.types
    odom = T["nav_msgs/msg/Odometry"](
        header=T["std_msgs/msg/Header"](
            seq=3, stamp=T["builtin_interfaces/msg/Time"](sec=12, nanosec=5), frame_id="odom"
        ),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=1.5, y=-2.0, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            ),
            covariance=np.zeros(36),
        ),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](
                linear=T["geometry_msgs/msg/Vector3"](x=0.3, y=0.0, z=0.0),
                angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=-0.2),
            ),
            covariance=np.zeros(36),
        ),
    )
    with Writer1(path) as writer:
        connection = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        for k in range(3):
            writer.write(
                connection, 12_000_000_005 + k, store.serialize_ros1(odom, "nav_msgs/msg/Odometry")
            )
    return path


def test_ros1_bag_replays_as_cdr(tmp_path):
    got = list(read_recording(ros1_bag(tmp_path / "old.bag")))
    assert [r.stamp_ns for r in got] == [12_000_000_005, 12_000_000_006, 12_000_000_007]
    odom = Ros2Codec().decode(got[0])[0]
    assert (odom.stamp_ns, odom.x, odom.y, odom.vx, odom.omega) == (
        12_000_000_005,
        1.5,
        -2.0,
        0.3,
        -0.2,
    )
    assert recording_summary(tmp_path / "old.bag")["topics"] == {
        "/odom": {"type": "nav_msgs/msg/Odometry", "count": 3}
    }


def test_a_ros1_message_that_does_not_convert_is_skipped_and_the_rest_replay(tmp_path):
    bag = tmp_path / "odd.bag"
    good = ros1_bag(tmp_path / "good.bag")
    with AnyReader([good]) as reader:
        rows = [(c.msgtype, t, bytes(d)) for c, t, d in reader.messages()]
    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(bag) as writer:
        connection = writer.add_connection("/odom", rows[0][0], typestore=store)
        for k, (_, t, data) in enumerate(rows):
            writer.write(connection, t, data[:7] if k == 1 else data)
    got = list(read_recording(bag))
    assert isinstance(got[1], SkippedPart) and got[1].stream == "/odom"
    assert got[1].problem.startswith(
        f"{bag}: /odom at 12000000006 ns is not a valid nav_msgs/msg/Odometry and was skipped"
    )
    assert [g.stamp_ns for g in got if isinstance(g, RawMessage)] == [
        12_000_000_005,
        12_000_000_007,
    ]


def test_ros1_bag_with_a_broken_index(tmp_path):
    bag = ros1_bag(tmp_path / "old.bag")
    data = bag.read_bytes()
    bag.write_bytes(data[: len(data) - 40])
    with pytest.raises(RecordingError, match=r"old\.bag: cannot open the bag"):
        read_recording(bag)


def test_not_recordings(tmp_path):
    with pytest.raises(RecordingError, match=r"nothing\.mcap: no such file or folder"):
        read_recording(tmp_path / "nothing.mcap")
    text = tmp_path / "notes.mcap"
    text.write_text("hello")
    with pytest.raises(RecordingError, match=r"notes\.mcap: not a recording"):
        read_recording(text)
    with pytest.raises(RecordingError, match=r"no metadata\.yaml"):
        recording_summary(tmp_path)
    renamed = tmp_path / "old.data"
    renamed.write_bytes(ros1_bag(tmp_path / "x.bag").read_bytes())
    with pytest.raises(RecordingError, match=r"must end in \.bag"):
        read_recording(renamed)
