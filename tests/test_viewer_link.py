"""A viewer link tells each pause once, even when its thread is stuck inside rerun and says
nothing (seen in CI: a handshake with a viewer that never reads stalled for a whole run)."""

from __future__ import annotations

import threading
import time

import rerun as rr
from rerun.chunk import RrdReader
from tracklens.app.outputs.calls import Introduction, StaticCalls
from tracklens.app.outputs.viewer_link import Recording, ViewerLink

URL = "rerun+http://127.0.0.1:9/proxy"  # never connected: the link below stubs rerun's calls
INTRO = Introduction("tracklens-test", "rec", None, "test", {}, "tracklens")


class StuckLink(ViewerLink):
    """A link whose connection attempt blocks until `release` is set, then succeeds."""

    def __init__(self, **kwargs) -> None:
        self.release = threading.Event()
        super().__init__(URL, INTRO, StaticCalls(), **kwargs)

    def _connect(self, rec: rr.RecordingStream) -> bool:
        self.release.wait(10.0)
        return True

    def _flush(self, rec: rr.RecordingStream) -> bool:
        return True


class UnansweredLink(StuckLink):
    """A link whose connection attempt fails at once: its thread tells the pause itself."""

    def _connect(self, rec: rr.RecordingStream) -> bool:
        return False


def submit_for(link: ViewerLink, seconds: float) -> list[tuple[str, str]]:
    changes: list[tuple[str, str]] = []
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        link.submit([])
        changes += link.state_changes()
        time.sleep(0.01)
    return changes


def test_a_link_stuck_inside_rerun_is_told_from_the_logging_side():
    link = StuckLink(maxsize=4, silent_s=0.3)
    try:
        early = submit_for(link, 0.2)
        assert early == []  # not yet: the link's own thread normally tells first
        later = submit_for(link, 0.6)
        assert len(later) == 1, later  # once, not once per drop
        level, text = later[0]
        assert level == "WARN" and URL in text and "does not answer" in text
        assert link.dropped > 20
    finally:
        link.release.set()
        link.close()
    assert link.sent > 0  # once released it sent what was queued


def test_a_pause_the_thread_tells_is_not_told_twice():
    link = UnansweredLink(maxsize=4, silent_s=0.2, retry_s=30.0)
    try:
        changes = submit_for(link, 0.8)
    finally:
        link.close()
    assert [level for level, _ in changes] == ["WARN"], changes
    assert "does not answer: dropping log items" in changes[0][1]


class MemoryLink(ViewerLink):
    """A link whose stream writes to memory: what a viewer on it would have been sent."""

    def _new_stream(self) -> rr.RecordingStream:
        rec = super()._new_stream()
        self.memory = rec.memory_recording()
        return rec

    def _connect(self, rec: rr.RecordingStream) -> bool:
        self._statics_sent = self._statics.version  # a connection (nothing to introduce)
        self.connected_once.set()
        return True

    def __init__(self, statics: StaticCalls) -> None:
        self.connected_once = threading.Event()
        super().__init__(URL, INTRO, statics)


def test_static_data_logged_after_the_link_connected_reaches_the_viewer(tmp_path) -> None:
    statics = StaticCalls()
    link = MemoryLink(statics)
    stream = rr.RecordingStream("tracklens-test", recording_id="rec", make_default=False)
    recording = Recording(stream, [link], statics)
    assert link.connected_once.wait(5.0)
    # the camera's pinhole, logged once the run is wired: after the link connected
    recording.log("ball/camera", rr.Pinhole(focal_length=500.0, width=640, height=480), static=True)
    recording.set_time("frame", sequence=0)
    recording.log("ball/plots/distance", rr.Scalars(1.0))
    recording.end_item()
    deadline = time.monotonic() + 5.0
    while link.sent < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    path = tmp_path / "viewer.rrd"
    path.write_bytes(link.memory.drain_as_bytes())
    link.close()
    sent = RrdReader(path).stream().collect().stream()
    assert {c.entity_path for c in sent} >= {"/ball/camera", "/ball/plots/distance"}
