"""Opening a Rerun recording, and the one logging thread the control path hands its results to.

On a live source the control path never waits on the viewer: `RerunSink.submit` puts an item in
a bounded drop-oldest queue and returns. A replay (a file, a recording, the simulator unpaced)
has no deadline, so its sink is lossless: `submit` waits for room (back-pressure to the source)
and every frame reaches the file. One thread sets the timelines (`set_time` is per thread) and
calls the log function. Everything here uses an explicit `rr.RecordingStream`, never rerun's
global or thread-local default, so two recordings can coexist in one process.
"""

from __future__ import annotations

import logging
import os
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Generic, Protocol, TypeVar

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from tracklens.app.outputs.calls import Introduction, StaticCalls, send_introduction
from tracklens.app.outputs.file_parts import FileParts
from tracklens.app.outputs.viewer_link import Recording, ViewerLink, check_url
from tracklens.blueprints.archetypes import RUN_EVENTS
from tracklens.blueprints.items import FrameItem

log = logging.getLogger(__name__)

FRAME_TIMELINE = "frame"
SENSOR_TIMELINE = "sensor_time"
EVENTS_ENTITY = RUN_EVENTS
PROPERTIES_NAME = "tracklens"

N = TypeVar("N", int, float)
ItemT = TypeVar("ItemT")  # what the sink's log function takes: a FrameItem, in a run


# The file's stream batches its rows for up to 1 s or 2 MiB (rerun's default: 0.2 s). An .rrd's
# footer indexes every chunk, and rerun keeps that index in memory until the file is closed:
# with 0.2 s batches a live run at 30 fps grew about 40 KB a frame (`python -m bench.live_rss`).
# Longer batches grow it less but raise the high-water mark (4 s or 8 MiB: 60 MB more in
# tests/test_viewer_stall.py's 20 s run, against 23 MB). Nobody watches the file as it is
# written (a viewer has its own stream, `viewer_link`), and a run that ends by a signal flushes
# the batch; a kill -9 or a full disk loses the batch.
FILE_FLUSH_TICK_S = 1.0
FILE_FLUSH_BYTES = 2 * 2**20
# A live sink flushes its stream once a tick with this timeout: one that does not finish (a
# `--stdout` pipe nobody reads, a disk that cannot keep up) makes the sink drop frame items
# until one does. rerun buffers what a stalled sink cannot write without bound: 1.7 MB/s of
# JPEG frames into a stalled `| rerun -`.
BEHIND_FLUSH_S = 1.0


def file_batching() -> rr.ChunkBatcherConfig:
    """The file stream's batching; rerun's own variables (RERUN_FLUSH_TICK_SECS,
    RERUN_FLUSH_NUM_BYTES, RERUN_FLUSH_NUM_ROWS) still win where they are set."""
    config = rr.ChunkBatcherConfig(
        flush_tick=_env_number("RERUN_FLUSH_TICK_SECS", FILE_FLUSH_TICK_S, float),
        flush_num_bytes=_env_number("RERUN_FLUSH_NUM_BYTES", FILE_FLUSH_BYTES, int),
    )
    if "RERUN_FLUSH_NUM_ROWS" in os.environ:
        config.flush_num_rows = _env_number("RERUN_FLUSH_NUM_ROWS", 0, int)
    return config


def _env_number(name: str, default: float, kind: type[N]) -> N:
    text = os.environ.get(name)
    if text is None:
        return kind(default)
    try:
        value = kind(text)
    except ValueError:
        raise ValueError(f"{name}={text!r} is not a number") from None
    if value < 0:
        raise ValueError(f"{name}={text!r} is negative")
    return value


def open_recording(
    application_id: str,
    *,
    save: Path | None,
    connect: str | Sequence[str] | None,
    blueprint: rrb.Blueprint,
    properties: dict[str, str],
    recording_name: str,
    stdout: bool = False,
    part_s: float | None = None,
) -> Recording:
    """A new recording that writes a `.rrd` file (or standard output) and/or streams to gRPC
    viewers or servers.

    `stdout`: the recording goes to file descriptor 1 (for `| rerun -`), instead of `save`.
    `save`: a file sink (overwritten; its footer is written when the sink is closed, see
    `RerunSink.close` / `close_recording`), in parts of `part_s` seconds (`file_parts`; None:
    one file). `connect`: one or more `rerun+http://HOST:PORT/proxy`
    URLs, each a `ViewerLink` with its own thread and bounded queue (a viewer that is not there,
    stalls or comes back never slows the file or the caller); ValueError for a URL rerun does not
    take. With no output at all the recording is disabled (every log call is a cheap no-op).

    The blueprint is sent as the default blueprint to every output. The recording name and the
    properties (one property group `tracklens`, string values) are sent as recording properties.
    """
    urls = [connect] if isinstance(connect, str) else list(connect or [])
    for url in urls:
        check_url(url)  # before anything is opened
    recording_id = str(uuid.uuid4())
    rec = rr.RecordingStream(
        application_id,
        recording_id=recording_id,
        make_default=False,
        make_thread_default=False,
        default_enabled=save is not None or stdout,
        batcher_config=file_batching() if save is not None and not stdout else None,
    )
    values = {k: str(v) for k, v in properties.items()}
    intro = Introduction(
        application_id, recording_id, blueprint, recording_name, values, PROPERTIES_NAME
    )
    statics = StaticCalls()
    parts = None
    if stdout:
        rec.stdout(default_blueprint=blueprint)
        send_introduction(rec, intro, statics)
    elif save is not None:
        parts = FileParts(Path(save), intro, statics, part_s)
        parts.open(rec)
    links = [ViewerLink(url, intro, statics) for url in urls]
    return Recording(rec, links, statics, parts)


def close_recording(rec: Recording | rr.RecordingStream, timeout_s: float = 10.0) -> bool:
    """Flush and close every sink (a file sink writes its footer). Idempotent. False if that did
    not finish within `timeout_s` (a full disk: rerun's file sink then never finishes, and
    neither would its exit handler, which is taken off so the process can still end)."""
    complete = True
    try:
        rec.flush(timeout_sec=max(timeout_s, 0.0))
    except Exception as exc:  # a viewer that went away must not stop the file from being closed
        log.warning("rerun flush did not finish within %.1f s: %s", timeout_s, exc)
        complete = False
    closer = threading.Thread(target=rec.disconnect, name="rerun-close", daemon=True)
    closer.start()
    closer.join(max(timeout_s, 1.0))
    if closer.is_alive():
        rr.unregister_shutdown()
        return False
    return complete


class FrameSink(Protocol):
    """Where a run hands its frames' items (blueprints.items.FrameItem) and its events: a
    RerunSink (shared by both runs of `--pipeline both`), or a test's recorder."""

    def submit(self, frame: int, stamp_ns: int, item: FrameItem) -> None: ...

    def event(
        self, frame: int, stamp_ns: int, text: str, level: str = ..., entity: str | None = ...
    ) -> None: ...


@dataclass(frozen=True)
class _Frame(Generic[ItemT]):
    frame: int
    stamp_ns: int
    payload: ItemT


@dataclass(frozen=True)
class _Event:
    frame: int
    stamp_ns: int
    text: str
    level: str = "INFO"
    entity: str = EVENTS_ENTITY  # the TextLog


class RerunSink(Generic[ItemT]):
    """Bounded queue to one logging thread; counts what it drops.

    Live (`lossless=False`): submit() never blocks and a full queue drops its oldest frame item.
    Lossless: submit() waits until the queue has room, so nothing is dropped; only a logging
    thread that makes no progress for `stall_s` (a stuck log function) makes it drop again,
    counted like any other drop, so a replay can never hang on its sink.

    The thread sets the `frame` (sequence) and `sensor_time` (timestamp, from stamp_ns) timelines
    on `rec`, then calls `log_fn(rec, item)`. Events go through the same queue, in order, to the
    `events` TextLog. When the queue is full the oldest *frame* item is dropped (events are kept
    unless the queue holds only events). A `log_fn` that raises is counted and logged, and the
    thread goes on. The item is handed over as is: do not mutate its arrays after submit().
    """

    def __init__(
        self,
        rec: Recording | rr.RecordingStream,
        log_fn: Callable[[Recording | rr.RecordingStream, ItemT], None],
        maxsize: int = 64,
        *,
        lossless: bool = False,
        stall_s: float = 30.0,
        relative_stamps: bool = False,
    ) -> None:
        if maxsize < 1:
            raise ValueError("maxsize must be at least 1")
        self._rec = rec
        # stamps from the source's start or the host's boot (a video, local devices), not from
        # 1970: `sensor_time` is then a duration, not a date in January 1970
        self.relative_stamps = relative_stamps
        self.lossless = lossless
        self._stall_s = stall_s
        self._log_fn = log_fn
        self._maxsize = maxsize
        self._queue: deque[_Frame[ItemT] | _Event] = deque()
        self._cond = threading.Condition()
        self._closing = False
        self._closed = False
        self._dropped = 0
        self._dropped_events = 0
        self._errors = 0
        self._logged = 0
        self._stalls = 0
        self.complete: bool | None = None  # after close(): did the recording's sinks finish
        self._busy = False
        self._behind = False  # live: the last flush timed out, frame items are dropped
        self._flushed_at = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="rerun-sink", daemon=True)
        self._thread.start()

    # --- control path -------------------------------------------------------------------

    def submit(self, frame: int, stamp_ns: int, item: ItemT) -> None:
        """Queue one frame's item for `log_fn`; when full, waits (lossless) or drops the oldest
        frame item (live)."""
        self._put(_Frame(int(frame), int(stamp_ns), item))

    def event(
        self, frame: int, stamp_ns: int, text: str, level: str = "INFO", entity: str | None = None
    ) -> None:
        """Queue a line for the TextLog at `entity` (None: the run's `events`) at that frame and
        time."""
        where = EVENTS_ENTITY if entity is None else entity
        self._put(_Event(int(frame), int(stamp_ns), str(text), level=level, entity=where))

    def _put(self, item: _Frame[ItemT] | _Event) -> None:
        with self._cond:
            if self._closing:
                self._dropped += 1
                return
            if self.lossless:
                self._wait_for_room()
            if len(self._queue) >= self._maxsize:
                self._drop_one()
            self._queue.append(item)
            self._cond.notify_all()

    def _wait_for_room(self) -> None:
        # Caller holds the lock. Every item the thread logs notifies; give up only when it has
        # logged nothing for stall_s.
        while len(self._queue) >= self._maxsize and not self._closing:
            progress = self._logged + self._errors
            if not self._cond.wait(self._stall_s) and progress == self._logged + self._errors:
                self._stalls += 1
                return

    def _drop_one(self) -> None:
        # Caller holds the lock. Prefer dropping the oldest frame item; events are rarer and
        # carry what the operator needs ("ball lost").
        for i, queued in enumerate(self._queue):
            if not isinstance(queued, _Event):
                del self._queue[i]
                self._dropped += 1
                return
        self._queue.popleft()
        self._dropped += 1
        self._dropped_events += 1

    # --- counters ------------------------------------------------------------------------

    @property
    def dropped(self) -> int:
        """Items dropped so far (queue full, or submitted after close began)."""
        with self._cond:
            return self._dropped

    @property
    def stalls(self) -> int:
        """Times a lossless submit gave up waiting (the thread logged nothing for stall_s)."""
        with self._cond:
            return self._stalls

    @property
    def recording(self) -> Recording | rr.RecordingStream:
        return self._rec

    @property
    def viewer_dropped(self) -> int:
        """Items the viewer links dropped (a viewer that was away or fell behind)."""
        return self._rec.viewer_dropped if isinstance(self._rec, Recording) else 0

    @property
    def errors(self) -> int:
        """Items whose log_fn raised."""
        with self._cond:
            return self._errors

    @property
    def logged(self) -> int:
        """Items logged (log_fn returned, or the event was logged)."""
        with self._cond:
            return self._logged

    @property
    def pending(self) -> int:
        """Items waiting in the queue (not counting the one being logged)."""
        with self._cond:
            return len(self._queue)

    @property
    def maxsize(self) -> int:
        return self._maxsize

    # --- logging thread ------------------------------------------------------------------

    def _set_time(self, item: _Frame[ItemT] | _Event) -> None:
        self._rec.set_time(FRAME_TIMELINE, sequence=item.frame)
        if self.relative_stamps:
            self._rec.set_time(SENSOR_TIMELINE, duration=np.timedelta64(item.stamp_ns, "ns"))
        else:
            self._rec.set_time(SENSOR_TIMELINE, timestamp=np.datetime64(item.stamp_ns, "ns"))

    def _log_one(self, item: _Frame[ItemT] | _Event) -> None:
        self._set_time(item)
        if isinstance(item, _Event):
            self._rec.log(item.entity, rr.TextLog(item.text, level=item.level))
        else:
            self._log_fn(self._rec, item.payload)
        if isinstance(self._rec, Recording):
            for level, text in self._rec.end_item():
                self._rec.log(EVENTS_ENTITY, rr.TextLog(text, level=level))

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._queue and not self._closing:
                    self._cond.wait()
                if not self._queue:  # closing and drained
                    break
                item = self._queue.popleft()
                self._busy = True
                self._cond.notify_all()  # a lossless submit waiting for room
                skip = self._behind and isinstance(item, _Frame)
                self._dropped += skip  # the stream cannot write what it holds already
            ok = True
            try:
                if not skip:
                    self._log_one(item)
                if not self.lossless:
                    self._flush_on_tick()
            except Exception:
                ok = False
                with self._cond:
                    self._errors += 1
                    n = self._errors
                if n <= 3 or n % 100 == 0:
                    log.exception("rerun log function failed (%d so far)", n)
            with self._cond:
                self._busy = False
                if ok and not skip:
                    self._logged += 1
                self._cond.notify_all()
        self._report()

    def _flush_on_tick(self) -> None:
        """Live: once a tick, flush with a timeout; while flushes time out, frames are dropped."""
        now = time.monotonic()
        if now - self._flushed_at < FILE_FLUSH_TICK_S:
            return
        try:
            self._rec.flush(timeout_sec=BEHIND_FLUSH_S)
        except Exception:  # rerun's "Flush timed out"
            if not self._behind:
                log.warning(
                    "the recording's file or pipe is not keeping up (a flush took over %g s):"
                    " dropping frames until it does",
                    BEHIND_FLUSH_S,
                )
            self._behind = True
        else:
            self._behind = False
        self._flushed_at = time.monotonic()

    def _report(self) -> None:
        # Runs in the logging thread after the drain, at the last item's timelines.
        with self._cond:
            dropped, dropped_events, errors = self._dropped, self._dropped_events, self._errors
            logged = self._logged
        viewer_dropped = self.viewer_dropped
        level = (
            rr.TextLogLevel.WARN if dropped or errors or viewer_dropped else rr.TextLogLevel.INFO
        )
        text = (
            f"rerun sink closed: {logged} items logged, {dropped} dropped "
            f"({dropped_events} of them events), {errors} log errors"
        )
        if isinstance(self._rec, Recording):
            for link in self._rec.links:
                text += f"; viewer {link.url}: {link.dropped} items dropped"
        try:
            self._rec.log(EVENTS_ENTITY, rr.TextLog(text, level=level))
        except Exception:
            log.exception("could not log the sink's closing report")
        log.log(logging.WARNING if dropped or errors else logging.INFO, text)

    # --- shutdown ------------------------------------------------------------------------

    def wait_idle(self, timeout_s: float = 10.0) -> bool:
        """Block until everything submitted so far is logged (tests, benchmarks). True if idle."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._queue or self._busy:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    def close(self, timeout_s: float = 10.0) -> None:
        """Drain the queue, report the drop count as an event, flush, close the sinks, join.

        Idempotent. Later submit()/event() calls are dropped (and counted). If the thread does not
        finish within timeout_s (a stuck log_fn) the sinks are flushed and closed anyway.
        """
        with self._cond:
            if self._closed:
                return
            self._closed = True
            self._closing = True
            self._cond.notify_all()
        deadline = time.monotonic() + timeout_s
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            log.warning("rerun sink thread still busy after %.1f s; closing anyway", timeout_s)
        self.complete = close_recording(self._rec, max(deadline - time.monotonic(), 1.0))

    def __enter__(self) -> RerunSink[ItemT]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
