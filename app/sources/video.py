"""`--source video:PATH`: a video file's frames, replayed as fast as the run takes them (or
paced by their stamps with `--realtime`)."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

from tracklens.app import health as h
from tracklens.app.health import Health
from tracklens.app.sources.live import LinkEvent, frame_stream
from tracklens.app.sources.request import OpenedSource, SourceRequest
from tracklens.app.sources.spec import SourceKind, SourceSpec, replay
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.video import SkippedFrame, VideoCutError, VideoFileSource


def parse_video(text: str, scenario: str) -> SourceSpec | None:
    kind, _, target = text.partition(":")
    return SourceSpec(SourceKind.VIDEO, target) if kind == SourceKind.VIDEO and target else None


def open_video(request: SourceRequest) -> OpenedSource:
    source = VideoFileSource(Path(request.spec.target))  # VideoOpenError: unreadable
    if source.note:
        print(f"tracklens: note: {source.note}", file=sys.stderr)
    frames = video_frames(source, request.health)
    return OpenedSource(replay(frames, realtime=request.options.realtime))


def video_frames(source: VideoFileSource, health: Health) -> Iterator[CameraFrame | LinkEvent]:
    """The file's frames; one that does not decode is counted (`corrupt image`) and told, and
    a file cut short ends the replay with an event saying where."""
    stream = frame_stream(source.camera_id)
    last = 0
    try:
        for item in source.frames():
            if isinstance(item, SkippedFrame):
                text = health.fault(stream, h.CORRUPT_IMAGE, f"{source.path}: {item.problem}")
                if text is not None:
                    yield LinkEvent(item.stamp_ns, text, "WARN")
                continue
            last = item.stamp_ns
            yield item
    except VideoCutError as e:
        health.fault(str(source.path), h.RECORDING_CUT, str(e))
        yield LinkEvent(last, str(e), "ERROR")
