"""`--source video:PATH`: a video file's frames, replayed as fast as the run takes them (or
paced by their stamps with `--realtime`)."""

from __future__ import annotations

from pathlib import Path

from tracklens.app.sources.request import OpenedSource, SourceRequest
from tracklens.app.sources.spec import SourceKind, SourceSpec, replay
from tracklens.drivers.video import VideoFileSource


def parse_video(text: str, scenario: str) -> SourceSpec | None:
    kind, _, target = text.partition(":")
    return SourceSpec(SourceKind.VIDEO, target) if kind == SourceKind.VIDEO and target else None


def open_video(request: SourceRequest) -> OpenedSource:
    frames = VideoFileSource(Path(request.spec.target)).frames()  # VideoOpenError: unreadable
    return OpenedSource(replay(frames, realtime=request.options.realtime))
