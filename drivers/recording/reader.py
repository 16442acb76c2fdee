"""Replay recordings as RawMessages: MCAP files (the ``mcap`` package), ROS 2 bag folders (sqlite3
or mcap storage) and ROS 1 ``.bag`` files (both through ``rosbags.highlevel.AnyReader``).

Order: log time. A truncated MCAP (a recorder killed before ``close()``) has no index: it is read
front to back in the non-seeking stream mode, in file order (which is log-time order for
McapRecorder's files), every complete record is yielded, then RecordingError says where it was cut.
ROS 1 messages are converted to CDR (rosbags' ``ros1_to_cdr``) so they feed the same decoder.

A part that cannot be read but can be stepped over (an MCAP chunk whose data is damaged, a ROS 1
message that does not convert) is yielded as a SkippedPart, and the reading goes on after it.
"""

from __future__ import annotations

import heapq
import io
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mcap.data_stream import ReadDataStream
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, ChunkIndex, McapRecord, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.summary import Summary
from rosbags.highlevel import AnyReader
from tracklens.drivers.ros2.topics import RawMessage
from tracklens.drivers.ros2.types import TYPESTORE

MCAP_MAGIC = b"\x89MCAP0\r\n"
ROSBAG1_MAGIC = b"#ROSBAG V2.0\n"
SQLITE_MAGIC = b"SQLite format 3\x00"
# A chunk claiming more than this once decompressed is refused unread (a decompression bomb);
# recorders write chunks of a few hundred KB to a few MB.
MAX_CHUNK_BYTES = 1 << 30


class RecordingError(Exception):
    """A recording that cannot be read (or not to its end); the message names the file."""


@dataclass(frozen=True)
class SkippedPart:
    """A part of a recording that could not be read, stepped over: an MCAP chunk or one ROS 1
    message. ``stream``: its topic, or the recording's path where the part held several topics;
    ``problem`` names the file, where in it, and what was wrong."""

    stream: str
    problem: str


def read_recording(path: Path) -> Iterator[RawMessage | SkippedPart]:
    """The messages of the recording at ``path``, in log-time order, and a SkippedPart for each
    part stepped over. The path is checked now (RecordingError if it is missing or not a
    recording); an error that ends the reading (a cut file) comes while iterating.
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


def _read_mcap(path: Path) -> Iterator[RawMessage | SkippedPart]:
    if _is_complete_mcap(path):
        with path.open("rb") as f:
            try:
                summary = SeekingReader(f).get_summary()
            except Exception:  # a damaged summary: the stream mode below says what is wrong
                summary = None
            if summary is not None and summary.chunk_indexes:
                yield from _read_indexed(path, f, summary)
                return
    yield from _read_stream(path)


def _read_indexed(path: Path, f: IO[bytes], summary: Summary) -> Iterator[RawMessage | SkippedPart]:
    """Chunk by chunk, in log-time order: chunks are opened by their first message's time, and
    a message is yielded once no chunk still to be opened can hold an earlier one (chunks may
    overlap in time). A chunk that does not read is a SkippedPart; the chunks after it are read."""
    size = path.stat().st_size
    defined = _Definitions(dict(summary.schemas), dict(summary.channels))
    pending: list[tuple[int, int, int, RawMessage]] = []  # (log time, chunk offset, k, message)
    for index in sorted(
        summary.chunk_indexes, key=lambda c: (c.message_start_time, c.chunk_start_offset)
    ):
        while pending and pending[0][0] < index.message_start_time:
            yield heapq.heappop(pending)[3]
        try:
            records = _chunk_records(_indexed_chunk(f, index, size))
        except Exception as exc:
            where = f"the chunk at byte {index.chunk_start_offset}"
            yield _skipped_chunk(path, where, defined.channels, index, exc)
            continue
        where = f"in the chunk at byte {index.chunk_start_offset}"
        for k, record in enumerate(records):
            item = defined.read(path, record, where)
            if isinstance(item, SkippedPart):
                yield item
            elif item is not None and isinstance(record, Message):
                heapq.heappush(pending, (record.log_time, index.chunk_start_offset, k, item))
    while pending:
        yield heapq.heappop(pending)[3]


@dataclass
class _Definitions:
    """The schemas and channels an MCAP has defined so far, and its messages read by them."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)

    def read(self, path: Path, record: McapRecord, where: str) -> RawMessage | SkippedPart | None:
        """A schema or channel is kept (None); a message is a RawMessage (CDR), None (another
        encoding), or a SkippedPart (on a channel never defined; ``where`` says where it was)."""
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Message):
            channel = self.channels.get(record.channel_id)
            if channel is None:
                return _unknown_channel(path, record, where)
            if channel.message_encoding == "cdr":
                return _raw(self.schemas.get(channel.schema_id), channel, record)
        return None


def _indexed_chunk(f: IO[bytes], index: ChunkIndex, size: int) -> Chunk:
    """The chunk that ``index`` points at, read within the bytes the index gives it."""
    if not 0 < index.chunk_length <= size - index.chunk_start_offset:
        raise ValueError(f"its index gives {index.chunk_length} bytes, past the end of the file")
    f.seek(index.chunk_start_offset)
    record = io.BytesIO(f.read(index.chunk_length))
    record.seek(1 + 8)  # the opcode and the record's length
    return Chunk.read(ReadDataStream(record))


def _chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The records a chunk holds, its CRC checked; ValueError for a chunk too large to open."""
    if chunk.uncompressed_size > MAX_CHUNK_BYTES:
        raise ValueError(
            f"it claims {chunk.uncompressed_size} bytes decompressed (at most {MAX_CHUNK_BYTES})"
        )
    return breakup_chunk(chunk, validate_crc=True)


def _unknown_channel(path: Path, message: Message, where: str) -> SkippedPart:
    return SkippedPart(
        str(path),
        f"{path}: a message {where} is on channel {message.channel_id}, which the file never"
        " defines, and was skipped",
    )


def _skipped_chunk(
    path: Path,
    where: str,
    channels: dict[int, Channel],
    index: ChunkIndex | None,
    exc: Exception,
) -> SkippedPart:
    """A damaged chunk (``where`` in the file); the index, when the file has one, says its
    topics."""
    topics = sorted(
        {channels[c].topic for c in index.message_index_offsets if c in channels}
        if index is not None
        else ()
    )
    held = f" ({', '.join(topics)})" if topics else ""
    return SkippedPart(
        topics[0] if len(topics) == 1 else str(path),
        f"{path}: {where}{held} is damaged and was skipped, with its messages"
        f" ({type(exc).__name__}: {exc})",
    )


def _read_stream(path: Path) -> Iterator[RawMessage | SkippedPart]:
    """Front to back; every complete record (a damaged chunk skipped), then RecordingError
    unless the footer was reached."""
    size = path.stat().st_size
    defined = _Definitions()
    count = 0
    with path.open("rb") as f:
        # the chunks are opened here, so that a damaged one is skipped and not the end
        stream = StreamReader(f, emit_chunks=True).records
        records = _stream_records(path, f, stream, defined.channels)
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
            if isinstance(record, SkippedPart):
                yield record
                continue
            item = defined.read(path, record, f"in the first {good_until} bytes")
            count += isinstance(record, Message) and not isinstance(item, SkippedPart)
            if item is not None:
                yield item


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
            if isinstance(raw, SkippedPart):
                continue
            counts[raw.topic] += 1
            types[raw.topic] = raw.ros_type
            start = raw.stamp_ns if start is None else min(start, raw.stamp_ns)
            end = raw.stamp_ns if end is None else max(end, raw.stamp_ns)
    except RecordingError as exc:
        problem = str(exc)
    topics = {t: {"type": types[t], "count": counts[t]} for t in sorted(counts)}
    return _summary(path, "mcap", topics, start_ns=start, end_ns=end, problem=problem)


def _stream_records(
    path: Path, f: IO[bytes], records: Iterator[McapRecord], channels: dict[int, Channel]
) -> Iterator[McapRecord | SkippedPart]:
    """``records`` (read from ``f``) with each chunk opened into its records, or a SkippedPart
    where it does not open."""
    for record in records:
        if not isinstance(record, Chunk):
            yield record
            continue
        try:
            yield from _chunk_records(record)
        except Exception as exc:
            where = f"the chunk ending at byte {f.tell()}"  # a stream has no index of starts
            yield _skipped_chunk(path, where, channels, None, exc)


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


def _read_any(path: Path) -> Iterator[RawMessage | SkippedPart]:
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
                    yield SkippedPart(
                        connection.topic,
                        f"{path}: {connection.topic} at {timestamp} ns is not a valid "
                        f"{connection.msgtype} and was skipped ({type(exc).__name__}: {exc})",
                    )
                    continue
            yield RawMessage(connection.topic, connection.msgtype, timestamp, bytes(payload))
