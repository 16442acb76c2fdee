"""What a run hands the Rerun sink: one item per frame, each logged by the blueprint that owns it.

The sink's thread calls `ItemLog(frames)(rec, item)`, which is `item.log_to(rec, frames)`: the
item's own `log_frame`, in the recording's one video mode. A run of two pipelines shares one
sink, since each item knows its views; a new plot touches its blueprint and its result only.
"""

from __future__ import annotations

from typing import Any, Protocol

from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.video import FrameLogger


class FrameItem(Protocol):
    """One frame's results, as a blueprint logs them."""

    def log_to(self, rec: Recorder, frames: FrameLogger) -> None: ...


class ItemLog:
    """The sink's log function for blueprint items: each logs itself."""

    def __init__(self, frames: FrameLogger) -> None:
        self.frames = frames

    # `rec`: a RecordingStream, or the app's fan-out to viewers that has its methods
    def __call__(self, rec: Any, item: FrameItem) -> None:
        item.log_to(rec, self.frames)
