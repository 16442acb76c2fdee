"""`--source mcap:PATH`: a recording (an MCAP file or a ROS 2 bag folder) replayed, decoded as
the robot's topics were heard live (app.sources.zenoh.decoded)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from tracklens.app import health as h
from tracklens.app.errors import UserError
from tracklens.app.health import Health
from tracklens.app.outputs.progress import Progress, counted
from tracklens.app.sources.live import LinkEvent
from tracklens.app.sources.request import OpenedSource, SourceRequest
from tracklens.app.sources.spec import SourceKind, SourceSpec, replay
from tracklens.app.sources.zenoh import decoded, robot_codec
from tracklens.drivers.ros2.topics import Decoded, Ros2Codec


def parse_mcap(text: str, scenario: str) -> SourceSpec | None:
    kind, _, target = text.partition(":")
    return SourceSpec(SourceKind.MCAP, target) if kind == SourceKind.MCAP and target else None


def check_recording(path: Path) -> dict:
    """The recording's summary, or a UserError naming what is wrong with the file."""
    from tracklens.drivers.recording import RecordingError, recording_summary

    try:
        return recording_summary(path)
    except RecordingError as e:
        raise UserError(str(e)) from None


def recorded_messages(
    path: Path, codec: Ros2Codec, health: Health | None = None
) -> Iterator[Decoded | LinkEvent]:
    """A recording's messages, decoded in log-time order (see `decoded`); a damaged part is
    counted and told, and the replay goes on after it; a cut file ends the replay with an event
    saying where. Events take the last message's stamp (a damaged part's own times are not
    to be trusted)."""
    from tracklens.drivers.recording import RecordingError, SkippedPart, read_recording

    health = health or Health()
    last = 0
    try:
        for item in read_recording(path):
            if isinstance(item, SkippedPart):
                text = health.fault(item.stream, h.PART_SKIPPED, item.problem)
                if text is not None:
                    yield LinkEvent(last, text, "WARN")
                continue
            last = item.stamp_ns
            yield from decoded((item,), codec, health)
    except RecordingError as e:
        health.fault(str(path), h.RECORDING_CUT, str(e))
        yield LinkEvent(last, str(e), "ERROR")


def open_mcap(request: SourceRequest) -> OpenedSource:
    """The recording's messages, counted on a progress line; its camera_info may describe the
    camera (`recording`)."""
    path = Path(request.spec.target)
    summary = check_recording(path)
    progress = Progress(f"replaying {path}", total=summary["message_count"])
    codec = robot_codec(request)
    messages = counted(recorded_messages(path, codec, request.health), progress)
    return OpenedSource(replay(messages, realtime=request.options.realtime), recording=path)
