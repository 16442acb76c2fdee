"""Replay recordings as RawMessages: MCAP files (the ``mcap`` package), ROS 2 bag folders (sqlite3
or mcap storage) and ROS 1 ``.bag`` files (both through ``rosbags.highlevel.AnyReader``).

Order: log time. A truncated MCAP (a recorder killed before ``close()``) has no index: it is read
front to back in the non-seeking stream mode, in file order (which is log-time order for
McapRecorder's files), every complete record is yielded, then RecordingError says where it was cut.
ROS 1 messages are converted to CDR (rosbags' ``ros1_to_cdr``) so they feed the same decoder.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from mcap.reader import SeekingReader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader
from tracklens.drivers.ros2.topics import RawMessage
from tracklens.drivers.ros2.types import TYPESTORE

MCAP_MAGIC = b"\x89MCAP0\r\n"
ROSBAG1_MAGIC = b"#ROSBAG V2.0\n"
SQLITE_MAGIC = b"SQLite format 3\x00"


class RecordingError(Exception):
    """A recording that cannot be read (or not to its end); the message names the file."""


def read_recording(path: Path) -> Iterator[RawMessage]:
    """The messages of the recording at ``path``, in log-time order. The path is checked now
    (RecordingError if it is missing or not a recording); reading errors come while iterating.
    ``stamp_ns`` is the MCAP publish time (McapRecorder stores the message's stamp there), else
    the log time. Topics and types are yielded as recorded, unknown ones included."""
    path = Path(path)
    kind = _kind(path)
    if kind == "mcap":
        return _read_mcap(path)
    with _open_any(path):
        pass  # open once now, so a broken bag fails here and not at the first next()
    return _read_any(path)


def recording_summary(path: Path) -> dict[str, Any]:
    """For a progress display: ``{"path", "format", "topics": {topic: {"type", "count"}},
    "message_count", "start_ns", "end_ns", "complete", "problem"}``. A truncated MCAP is
    summarised from its readable prefix, with complete False and the problem stated."""
    path = Path(path)
    kind = _kind(path)
    if kind == "mcap":
        return _mcap_summary(path)
    with _open_any(path) as reader:
        topics = {
            topic: {"type": info.msgtype, "count": info.msgcount}
            for topic, info in sorted(reader.topics.items())
        }
        count = reader.message_count
        return _summary(
            path,
            kind,
            topics,
            start_ns=reader.start_time if count else None,
            end_ns=reader.end_time - 1 if count else None,  # rosbags' end_time is exclusive
        )


def _summary(
    path: Path,
    kind: str,
    topics: dict[str, dict[str, Any]],
    *,
    start_ns: int | None,
    end_ns: int | None,
    problem: str = "",
) -> dict[str, Any]:
    return {
        "path": str(path),
        "format": kind,
        "topics": topics,
        "message_count": sum(t["count"] for t in topics.values()),
        "start_ns": start_ns,
        "end_ns": end_ns,
        "complete": not problem,
        "problem": problem,
    }


def _kind(path: Path) -> str:
    """'mcap', 'rosbag2' (a bag folder or a lone .db3) or 'rosbag1'."""
    if not path.exists():
        raise RecordingError(f"{path}: no such file or folder")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise RecordingError(f"{path}: not a ROS 2 bag folder (it has no metadata.yaml)")
        return "rosbag2"
    try:
        with path.open("rb") as f:
            head = f.read(16)
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None
    if head.startswith(MCAP_MAGIC):
        return "mcap"
    if head.startswith(ROSBAG1_MAGIC):
        if path.suffix != ".bag":
            raise RecordingError(f"{path}: a ROS 1 bag, but its name must end in .bag")
        return "rosbag1"
    if head.startswith(SQLITE_MAGIC) and path.suffix == ".db3":
        return "rosbag2"
    raise RecordingError(
        f"{path}: not a recording (an MCAP file, a ROS 2 bag folder or a ROS 1 .bag)"
    )


# -- MCAP -----------------------------------------------------------------------------------------


def _is_complete_mcap(path: Path) -> bool:
    """True if the file ends in the closing magic that follows the footer."""
    size = path.stat().st_size
    if size < 2 * len(MCAP_MAGIC):
        return False
    with path.open("rb") as f:
        f.seek(size - len(MCAP_MAGIC))
        return f.read() == MCAP_MAGIC


def _raw(schema: Schema | None, channel: Channel, message: Message) -> RawMessage:
    ros_type = schema.name if schema is not None else ""
    stamp = message.publish_time or message.log_time
    return RawMessage(channel.topic, ros_type, stamp, bytes(message.data))


def _read_mcap(path: Path) -> Iterator[RawMessage]:
    if _is_complete_mcap(path):
        with path.open("rb") as f:
            try:
                reader = SeekingReader(f, validate_crcs=True)
                summary = reader.get_summary()
            except Exception:  # a damaged summary: the stream mode below says what is wrong
                summary = None
            if summary is not None:
                yield from _read_indexed(path, reader)
                return
    yield from _read_stream(path)


def _read_indexed(path: Path, reader: SeekingReader) -> Iterator[RawMessage]:
    messages = reader.iter_messages(log_time_order=True)
    while True:
        try:
            schema, channel, message = next(messages)
        except StopIteration:
            return
        except Exception as exc:
            raise RecordingError(f"{path}: damaged MCAP: {type(exc).__name__}: {exc}") from exc
        if channel.message_encoding == "cdr":
            yield _raw(schema, channel, message)


def _read_stream(path: Path) -> Iterator[RawMessage]:
    """Front to back; every complete record, then RecordingError unless the footer was reached."""
    size = path.stat().st_size
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    count = 0
    with path.open("rb") as f:
        records = StreamReader(f, validate_crcs=True).records
        good_until = 0
        while True:
            try:
                record = next(records)
            except StopIteration:
                return  # reached the footer: complete after all
            except Exception as exc:
                raise RecordingError(
                    f"{path}: truncated or damaged MCAP: the last complete record ends at byte "
                    f"{good_until} of {size}; {count} messages read, the rest is lost "
                    f"({type(exc).__name__}: {exc})"
                ) from exc
            good_until = f.tell()
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    raise RecordingError(
                        f"{path}: damaged MCAP: a message on unknown channel {record.channel_id}"
                    )
                count += 1
                if channel.message_encoding == "cdr":
                    yield _raw(schemas.get(channel.schema_id), channel, record)


def _mcap_summary(path: Path) -> dict[str, Any]:
    if _is_complete_mcap(path):
        with path.open("rb") as f:
            try:
                summary = SeekingReader(f).get_summary()
            except Exception:
                summary = None
        if summary is not None and summary.statistics is not None:
            stats = summary.statistics
            topics: dict[str, dict[str, Any]] = {}
            for channel_id, channel in sorted(summary.channels.items()):
                schema = summary.schemas.get(channel.schema_id)
                entry = topics.setdefault(
                    channel.topic, {"type": schema.name if schema else "", "count": 0}
                )
                entry["count"] += stats.channel_message_counts.get(channel_id, 0)
            empty = stats.message_count == 0
            return _summary(
                path,
                "mcap",
                dict(sorted(topics.items())),
                start_ns=None if empty else stats.message_start_time,
                end_ns=None if empty else stats.message_end_time,
            )
    counts: Counter[str] = Counter()
    types: dict[str, str] = {}
    start = end = None
    problem = ""
    try:
        for raw in _read_stream(path):
            counts[raw.topic] += 1
            types[raw.topic] = raw.ros_type
            start = raw.stamp_ns if start is None else min(start, raw.stamp_ns)
            end = raw.stamp_ns if end is None else max(end, raw.stamp_ns)
    except RecordingError as exc:
        problem = str(exc)
    topics = {t: {"type": types[t], "count": counts[t]} for t in sorted(counts)}
    return _summary(path, "mcap", topics, start_ns=start, end_ns=end, problem=problem)


# -- rosbags (ROS 2 bag folders, ROS 1 bags) -----------------------------------------------------


@contextmanager
def _open_any(path: Path) -> Iterator[AnyReader]:
    """An open AnyReader on ``path``, closed on exit; RecordingError if it does not open."""
    try:
        reader = AnyReader([path], default_typestore=TYPESTORE)
        reader.open()
    except Exception as exc:  # rosbags' ReaderError, AnyReaderError, sqlite3 and yaml errors
        raise RecordingError(f"{path}: cannot open the bag: {exc}") from exc
    try:
        yield reader
    finally:
        reader.close()


def _read_any(path: Path) -> Iterator[RawMessage]:
    with _open_any(path) as reader:
        messages = reader.messages()
        while True:
            try:
                connection, timestamp, data = next(messages)
                payload: bytes | memoryview = data
            except StopIteration:
                return
            except Exception as exc:
                raise RecordingError(f"{path}: damaged bag: {exc}") from exc
            if not reader.is2:
                try:
                    # our ROS 2 store drops the ROS 1 header's seq; the bag's own store does not
                    store = (
                        TYPESTORE if connection.msgtype in TYPESTORE.fielddefs else reader.typestore
                    )
                    payload = store.ros1_to_cdr(data, connection.msgtype)
                except Exception as exc:
                    raise RecordingError(
                        f"{path}: {connection.topic} at {timestamp} ns: not a valid "
                        f"{connection.msgtype}: {exc}"
                    ) from exc
            yield RawMessage(connection.topic, connection.msgtype, timestamp, bytes(payload))
