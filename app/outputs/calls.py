"""Recorded `RecordingStream` calls, and what a fresh output is sent before them.

A viewer that (re)connects (`viewer_link`) and the next part of a live run's file (`file_parts`)
each start from nothing: they are sent the `Introduction` (default blueprint, recording name,
properties) and every static call so far (styling, annotation context, the camera), then the
temporal data from there on.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import rerun as rr
import rerun.blueprint as rrb


@dataclass(frozen=True)
class Call:
    """One recorded `RecordingStream` method call."""

    method: str
    args: tuple[object, ...]
    kwargs: dict[str, object] = field(default_factory=dict)

    def apply(self, rec: rr.RecordingStream) -> None:
        getattr(rec, self.method)(*self.args, **self.kwargs)


@dataclass(frozen=True)
class Introduction:
    """What a new output is sent first, before the static data."""

    application_id: str
    recording_id: str
    blueprint: rrb.Blueprint | None
    recording_name: str
    properties: dict[str, str]
    properties_name: str


class StaticCalls:
    """The static calls so far. A later one on the same entity with the same archetypes replaces
    the earlier, so the set stays as small as the static data. `version` counts the calls added,
    so an output can tell that it has not been sent the newest. Thread-safe."""

    def __init__(self) -> None:
        self._calls: dict[tuple[str, ...], Call] = {}
        self._lock = threading.Lock()
        self.version = 0

    def add(self, call: Call) -> None:
        key = (str(call.args[0]), *(type(a).__name__ for a in call.args[1:]))
        with self._lock:
            self._calls.pop(key, None)
            self._calls[key] = call
            self.version += 1

    def calls(self) -> tuple[int, list[Call]]:
        """(version, the calls of that version)."""
        with self._lock:
            return self.version, list(self._calls.values())


def introduce(
    rec: rr.RecordingStream,
    sink: rr.FileSink | rr.GrpcSink,
    intro: Introduction,
    statics: StaticCalls,
) -> int:
    """Swap `rec`'s sink for `sink` (the old one is flushed and closed), then send the
    introduction and the static calls; returns the statics' version sent."""
    rec.set_sinks(sink, default_blueprint=intro.blueprint)
    return send_introduction(rec, intro, statics)


def send_introduction(rec: rr.RecordingStream, intro: Introduction, statics: StaticCalls) -> int:
    """The recording name, the properties and the static calls, to `rec`'s sinks (the default
    blueprint goes with the sink); returns the statics' version sent."""
    rec.send_recording_name(intro.recording_name)
    if intro.properties:
        rec.send_property(
            intro.properties_name, rr.AnyValues(drop_untyped_nones=True, **intro.properties)
        )
    return send_statics(rec, statics)


def send_statics(rec: rr.RecordingStream, statics: StaticCalls) -> int:
    """Every static call so far, to `rec`; returns their version."""
    version, calls = statics.calls()
    for call in calls:
        call.apply(rec)
    return version
