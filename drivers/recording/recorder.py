"""Record RawMessages to MCAP with the ``ros2`` profile: a ``ros2msg`` schema per ROS type, one
``cdr`` channel per topic, the bytes stored exactly as given (ROS 2, Foxglove and rosbags open it).
Channels carry absolute topic names (``/odom``), as rosbag2 records them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
from collections import Counter
from pathlib import Path
from types import TracebackType

from mcap.writer import CompressionType, Writer
from tracklens.drivers.ros2.topics import RawMessage
from tracklens.drivers.ros2.types import msgdef, normalize_type, type_hash

PROFILE = "ros2"
LIBRARY = "tracklens"
_COMPRESSION = {
    "none": CompressionType.NONE,
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
}


def absolute_topic(topic: str) -> str:
    """``odom`` -> ``/odom`` (rosbag2's form; an absolute name stays as it is)."""
    return "/" + topic.strip("/")


class McapRecorder:
    """An MCAP file being written. ``close()`` (idempotent) writes the summary and footer, so the
    file is a complete MCAP; it may be called from a signal handler, even one that interrupts a
    ``write()`` (the close then happens as soon as that write returns), or from another thread.

    ``compression`` of the chunks: "none" (the default: JPEG payloads do not shrink, and the
    recording path stays cheap), "zstd" or "lz4". ``chunk_size``: bytes a chunk holds before it
    is written (256 KiB: a process killed before ``close()`` loses at most that much).

    A disk error while writing (a full disk, a file-size limit) ends the recording: ``error``
    says what it was, the file keeps the chunks written before it (a truncated MCAP, which
    ``read_recording`` reads up to the cut), and every later ``write()`` returns False and is
    counted in ``lost``.
    """

    def __init__(self, path: Path, *, compression: str = "none", chunk_size: int = 1 << 18) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f"compression {compression!r} is not one of {', '.join(_COMPRESSION)}")
        self.path = Path(path)
        self._file = self.path.open("wb")
        self._writer = Writer(
            self._file, chunk_size=chunk_size, compression=_COMPRESSION[compression]
        )
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}  # topic -> (channel id, ROS type)
        self._counts: Counter[str] = Counter()
        self._cond = threading.Condition(threading.RLock())
        self._writing_thread: int | None = None
        self._close_pending = False
        self._closing = False
        self._size = 0
        self.error: OSError | None = None
        self.lost = 0  # messages not recorded for a disk error
        self.refused: Counter[str] = Counter()  # messages refused (the ValueErrors), by topic

    def write(self, raw: RawMessage, log_time_ns: int | None = None) -> bool:
        """Append ``raw`` (log time: ``log_time_ns``, else its stamp; publish time: its stamp).
        Returns False, writing nothing, once the recorder is closed. A topic keeps the ROS type
        of its first message: another type on it is a ValueError, and so is a stamp MCAP
        cannot store (below 0 or from 2^64 on: one went into the chunk and broke the file)."""
        me = threading.get_ident()
        with self._cond:
            self._writing_thread = me  # first, so a close() from a signal handler defers
            if self._closing:
                self._writing_thread = None
                self.lost += self.error is not None
                return False
        raw = dataclasses.replace(raw, topic=absolute_topic(raw.topic))
        try:
            log_time = raw.stamp_ns if log_time_ns is None else log_time_ns
            for stamp in (raw.stamp_ns, log_time):
                if not 0 <= stamp < 2**64:
                    raise ValueError(f"{raw.topic}: stamp {stamp} is not a time MCAP can store")
            channel_id = self._channel(raw)
            self._writer.add_message(
                channel_id,
                log_time=log_time,
                data=raw.data,
                publish_time=raw.stamp_ns,
                sequence=self._counts[raw.topic] % 2**32,
            )
            self._counts[raw.topic] += 1
        except OSError as exc:
            self._fail(exc)
            return False
        except ValueError:
            self.refused[raw.topic] += 1
            raise
        finally:
            with self._cond:
                self._writing_thread = None
                pending = self._close_pending
                self._cond.notify_all()
            if pending:
                self.close()
        return True

    def _fail(self, exc: OSError) -> None:
        """A disk error: stop recording, keep what reached the file."""
        with self._cond:
            self.error = exc
            self.lost += 1
            self._closing = True
        self._close_file()  # what is still buffered cannot be written either

    def _close_file(self) -> None:
        """Close the file, keeping its size; a disk that fails now is already the error."""
        with contextlib.suppress(OSError, ValueError):
            self._size = self._file.tell()
        with contextlib.suppress(OSError):
            self._file.close()

    def _channel(self, raw: RawMessage) -> int:
        ros_type = normalize_type(raw.ros_type)
        known = self._channels.get(raw.topic)
        if known is not None:
            if known[1] != ros_type:
                raise ValueError(f"topic {raw.topic!r} is recorded as {known[1]}, got {ros_type}")
            return known[0]
        if ros_type not in self._schemas:
            self._schemas[ros_type] = self._writer.register_schema(
                name=ros_type, encoding="ros2msg", data=msgdef(ros_type).encode()
            )
        channel_id = self._writer.register_channel(
            topic=raw.topic,
            message_encoding="cdr",
            schema_id=self._schemas[ros_type],
            metadata={"offered_qos_profiles": "", "topic_type_hash": type_hash(ros_type)},
        )
        self._channels[raw.topic] = (channel_id, ros_type)
        return channel_id

    def counts(self) -> dict[str, int]:
        """Messages written so far, per (absolute) topic."""
        return dict(self._counts)

    @property
    def bytes_written(self) -> int:
        """Bytes in the file so far (chunks reach the file when full, and at close)."""
        return self._size if self._file.closed else self._file.tell()

    @property
    def closed(self) -> bool:
        return self._closing

    def close(self) -> None:
        """Finish the file: summary, footer, closing magic. Safe to call more than once."""
        with self._cond:
            if self._closing:
                return
            if self._writing_thread == threading.get_ident():
                self._close_pending = True  # we interrupted our own write(): it closes after
                return
            self._closing = True  # refuse new writes, then let the one in progress finish
            while self._writing_thread is not None:
                self._cond.wait()
        try:
            self._writer.finish()
            self._file.flush()
        except OSError as exc:  # the disk filled as the summary was written: the chunks stay
            self.error = self.error or exc
        finally:
            self._close_file()

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
