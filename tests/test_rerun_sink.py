"""The logging sink: submit never blocks, drops are counted and bounded, close drains and closes."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pytest
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader
from tracklens.app.outputs.rerun_sink import (
    FILE_FLUSH_TICK_S,
    RerunSink,
    close_recording,
    open_recording,
)

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)


def disabled_recording() -> rr.RecordingStream:
    return open_recording(
        "tracklens_test_sink",
        save=None,
        connect=None,
        blueprint=rrb.Blueprint(rrb.TextLogView(origin="events")),
        properties={},
        recording_name="disabled",
    )


def file_recording(path: Path, name: str = "sink test") -> rr.RecordingStream:
    return open_recording(
        "tracklens_test_sink",
        save=path,
        connect=None,
        blueprint=rrb.Blueprint(rrb.TextLogView(origin="events"), rrb.TimePanel(timeline="frame")),
        properties={"who": name},
        recording_name=name,
    )


class Gate:
    """A log_fn that records what it got and blocks until released."""

    def __init__(self) -> None:
        self.started = threading.Event()
        self.release = threading.Event()
        self.seen: list = []

    def __call__(self, rec: rr.RecordingStream, item) -> None:
        self.started.set()
        self.release.wait(30.0)
        self.seen.append(item)


def test_submit_never_blocks_on_a_stuck_logger_and_drops_the_oldest():
    gate = Gate()
    sink = RerunSink(disabled_recording(), gate, maxsize=8)
    sink.submit(0, 0, "first")
    assert gate.started.wait(5.0)  # the thread holds "first" and is stuck in log_fn
    t0 = time.perf_counter()
    for i in range(1, 1001):
        sink.submit(i, i, i)
    elapsed = time.perf_counter() - t0
    # a thousand submits against a logger stuck for 30 s: waiting on it would take that long
    assert elapsed < 20.0
    assert sink.pending == 8  # bounded
    assert sink.dropped == 1000 - 8
    gate.release.set()
    assert sink.wait_idle(10.0)
    assert gate.seen == ["first", *range(993, 1001)]  # the newest survive
    sink.close()
    assert sink.logged == 9


def test_a_lossless_sink_waits_for_room_and_keeps_every_item():
    gate = Gate()
    sink = RerunSink(disabled_recording(), gate, maxsize=4, lossless=True)
    sink.submit(0, 0, "first")
    assert gate.started.wait(5.0)
    for i in range(1, 5):
        sink.submit(i, i, i)  # the queue is full now; the next submit must wait
    producer = threading.Thread(target=lambda: [sink.submit(i, i, i) for i in range(5, 40)])
    producer.start()
    producer.join(0.3)
    assert producer.is_alive()  # back-pressure: it waits on the stuck logger
    assert sink.pending == 4 and sink.dropped == 0
    gate.release.set()
    producer.join(10.0)
    assert not producer.is_alive()
    sink.close()
    assert gate.seen == ["first", *range(1, 40)]
    assert sink.dropped == 0 and sink.stalls == 0


def test_a_lossless_sink_gives_up_on_a_logger_that_never_moves():
    gate = Gate()
    sink = RerunSink(disabled_recording(), gate, maxsize=2, lossless=True, stall_s=0.05)
    sink.submit(0, 0, "first")
    assert gate.started.wait(5.0)
    for i in range(1, 6):
        sink.submit(i, i, i)  # 1 and 2 fill the queue; 3, 4, 5 each wait 0.05 s, then drop
    assert sink.stalls == 3 and sink.dropped == 3
    gate.release.set()
    sink.close()
    assert gate.seen == ["first", 4, 5]


def test_events_survive_a_full_queue_of_frames():
    gate = Gate()
    sink = RerunSink(disabled_recording(), gate, maxsize=4)
    sink.submit(0, 0, "first")
    assert gate.started.wait(5.0)
    for i in range(1, 5):
        sink.submit(i, i, i)
    sink.event(5, 5, "ball lost", "WARN")
    sink.submit(6, 6, 6)
    gate.release.set()
    assert sink.wait_idle(10.0)
    # Frames 1 and 2 made room; the event was kept.
    assert gate.seen == ["first", 3, 4, 6]
    assert sink.dropped == 2
    assert sink.logged == 5  # four frames and the event
    sink.close()


def test_close_drains_everything_then_later_submits_are_dropped():
    seen = []

    def slowish(rec, item):
        time.sleep(0.001)
        seen.append(item)

    sink = RerunSink(disabled_recording(), slowish, maxsize=64)
    for i in range(50):
        sink.submit(i, i, i)
    sink.close(timeout_s=10.0)
    assert seen == list(range(50))
    assert sink.dropped == 0
    sink.submit(51, 51, 51)  # after close: counted, not raised, not logged
    assert sink.dropped == 1
    sink.close()  # idempotent


def test_a_raising_log_fn_does_not_kill_the_thread():
    seen = []

    def flaky(rec, item):
        if item % 3 == 0:
            raise RuntimeError("boom")
        seen.append(item)

    sink = RerunSink(disabled_recording(), flaky)
    for i in range(10):
        sink.submit(i, i, i)
    assert sink.wait_idle(10.0)
    assert sink.errors == 4  # 0, 3, 6, 9
    assert seen == [1, 2, 4, 5, 7, 8]
    sink.close()


def test_maxsize_must_be_positive():
    with pytest.raises(ValueError):
        RerunSink(disabled_recording(), lambda rec, item: None, maxsize=0)


def _frames_with(path: Path, entity: str, component: str) -> list[int]:
    out: list[int] = []
    for chunk in RrdReader(path).stream().collect().stream():
        if chunk.entity_path != entity:
            continue
        rb = chunk.to_record_batch()
        if component in rb.schema.names and "frame" in rb.schema.names:
            valid = pc.is_valid(rb.column(component))
            out += pc.filter(rb.column("frame"), valid).cast(pa.int64()).to_pylist()
    return sorted(out)


def _texts(path: Path) -> list[str]:
    out = []
    for chunk in RrdReader(path).stream().collect().stream():
        rb = chunk.to_record_batch()
        if chunk.entity_path == "/events" and "TextLog:text" in rb.schema.names:
            out += [t[0] for t in rb.column("TextLog:text").to_pylist()]
    return out


def test_the_thread_sets_both_timelines_and_close_finalises_the_file(tmp_path):
    path = tmp_path / "sink.rrd"
    rec = file_recording(path)

    def log_value(rec, value):
        rec.log("value", rr.Scalars(value))

    sink = RerunSink(rec, log_value)
    for i in range(20):
        sink.submit(i, 1_000_000_000 + i * 1_000, float(i))
    sink.event(19, 1_000_019_000, "done")
    sink.close()

    assert _frames_with(path, "/value", "Scalars:scalars") == list(range(20))
    chunks = list(RrdReader(path).stream().collect().stream())
    stamps = []
    for c in chunks:
        if c.entity_path == "/value":
            stamps += c.to_record_batch().column("sensor_time").cast(pa.int64()).to_pylist()
    assert sorted(stamps) == [1_000_000_000 + i * 1_000 for i in range(20)]
    texts = _texts(path)
    assert texts[0] == "done"
    assert texts[-1].startswith("rerun sink closed: 21 items logged, 0 dropped")
    assert len(RrdReader(path).store()) > 0  # the footer is there
    assert len(RrdReader(path).blueprints()) == 1


def test_relative_stamps_are_a_duration_not_a_date(tmp_path):
    """A video's stamps count from its start: `sensor_time` is a duration, not January 1970."""
    stamps = {}
    for relative in (False, True):
        path = tmp_path / f"{relative}.rrd"
        sink = RerunSink(
            file_recording(path), lambda rec, v: rec.log("value", rr.Scalars(v)),
            relative_stamps=relative,
        )  # fmt: skip
        sink.submit(0, 41_708_333, 1.0)
        sink.close()
        [column] = [
            c.to_record_batch().column("sensor_time")
            for c in RrdReader(path).stream().collect().stream()
            if c.entity_path == "/value"
        ]
        stamps[relative] = (column.type, column.cast(pa.int64()).to_pylist())
    assert pa.types.is_timestamp(stamps[False][0]) and pa.types.is_duration(stamps[True][0])
    assert stamps[False][1] == stamps[True][1] == [41_708_333]


def test_the_closing_report_counts_drops(tmp_path):
    path = tmp_path / "drops.rrd"
    gate = Gate()
    sink = RerunSink(file_recording(path), gate, maxsize=2)
    sink.submit(0, 0, 0)
    assert gate.started.wait(5.0)
    for i in range(1, 6):
        sink.submit(i, i, i)
    gate.release.set()
    sink.close()
    assert sink.dropped == 3
    assert _texts(path)[-1].startswith("rerun sink closed: 3 items logged, 3 dropped")


def test_two_recordings_coexist(tmp_path):
    a, b = tmp_path / "a.rrd", tmp_path / "b.rrd"
    sink_a = RerunSink(file_recording(a, "a"), lambda rec, v: rec.log("a", rr.Scalars(v)))
    sink_b = RerunSink(file_recording(b, "b"), lambda rec, v: rec.log("b", rr.Scalars(v)))
    for i in range(5):
        sink_a.submit(i, i, float(i))
        sink_b.submit(10 + i, i, float(i))
    sink_a.close()
    sink_b.close()
    assert _frames_with(a, "/a", "Scalars:scalars") == list(range(5))
    assert _frames_with(a, "/b", "Scalars:scalars") == []
    assert _frames_with(b, "/b", "Scalars:scalars") == list(range(10, 15))
    assert RrdReader(a).recordings()[0].recording_id != RrdReader(b).recordings()[0].recording_id


def test_no_output_means_a_disabled_recording():
    rec = disabled_recording()
    assert not rec.is_enabled()
    sink = RerunSink(rec, lambda rec, v: rec.log("x", rr.Scalars(v)))
    sink.submit(0, 0, 1.0)
    sink.close()
    assert sink.logged == 1 and sink.errors == 0


def test_the_file_batches_a_live_run_s_rows_into_few_chunks(tmp_path):
    """An .rrd's footer indexes every chunk, held in memory until the file closes; rows logged
    at a camera's pace go into a chunk an entity per FILE_FLUSH_TICK_S, not one per 0.2 s."""
    path = tmp_path / "paced.rrd"
    rec = file_recording(path)
    t0 = time.monotonic()
    for frame in range(30):
        rec.set_time("frame", sequence=frame)
        rec.log("paced", rr.Scalars([float(frame)]))
        time.sleep(0.03)
    elapsed = time.monotonic() - t0
    close_recording(rec)
    chunks = [c for c in RrdReader(path).stream() if c.entity_path == "/paced"]
    # rerun's 0.2 s default gives elapsed / 0.2 chunks (about 5 here)
    assert len(chunks) <= elapsed / FILE_FLUSH_TICK_S + 1.5, f"{len(chunks)} in {elapsed:.1f} s"
    assert sum(c.num_rows for c in chunks) == 30


class StalledStream:
    """A RecordingStream whose sink cannot write (a `--stdout` pipe nobody reads): its flush
    times out while `stalled` is set, as rerun's does."""

    def __init__(self) -> None:
        self.stalled = threading.Event()
        self.logged: list[str] = []

    def set_time(self, *args, **kwargs) -> None:
        pass

    def log(self, entity: str, *args, **kwargs) -> None:
        self.logged.append(entity)

    def flush(self, timeout_sec: float = 1e38) -> None:
        if self.stalled.is_set():
            raise RuntimeError("Flush timed out - not all log messages were sent")

    def disconnect(self) -> None:
        pass


def test_a_live_sink_whose_stream_cannot_write_drops_frames_until_it_can(monkeypatch):
    """rerun buffered what a stalled `| rerun -` could not take: 1.7 MB/s, without bound."""
    import tracklens.app.outputs.rerun_sink as rerun_sink

    monkeypatch.setattr(rerun_sink, "FILE_FLUSH_TICK_S", 0.0)  # a flush after every item
    stream = StalledStream()
    frames: list[int] = []
    sink = RerunSink(stream, lambda rec, item: frames.append(item))  # type: ignore[arg-type]
    sink.submit(0, 0, 0)
    assert sink.wait_idle(5.0) and frames == [0]
    stream.stalled.set()
    for k in range(1, 6):
        sink.submit(k, k, k)
        assert sink.wait_idle(5.0)
    sink.event(6, 6, "ball lost")
    assert sink.wait_idle(5.0)
    assert frames == [0, 1] and sink.dropped == 4  # the flush after frame 1 timed out
    assert stream.logged.count("events") == 1  # events still go
    stream.stalled.clear()
    for k in range(7, 10):
        sink.submit(k, k, k)
        assert sink.wait_idle(5.0)
    assert frames == [0, 1, 8, 9]  # frame 7's flush found the stream writing again
    sink.close()
