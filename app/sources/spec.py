"""The source kinds `--source` names, a parsed source, and the pacing of a finite replay.

Each kind is opened by its own module (app.sources.sim, video, zenoh, mcap, devices), listed in
app.sources.registry. Replay of a finite source is as fast as possible and deterministic unless
`realtime` paces it by the messages' own stamps.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator, Iterable
from dataclasses import dataclass
from typing import Protocol, TypeVar

from tracklens.pipelines.compat import StrEnum

YIELD_EVERY = 8  # let the event loop breathe (signals, other tasks) every few messages


class Stamped(Protocol):
    """A message with its sensor stamp: what replay() paces by."""

    @property
    def stamp_ns(self) -> int: ...


M = TypeVar("M", bound=Stamped)


class SourceKind(StrEnum):
    """Where a run's messages come from: the kinds `--source` names."""

    SIM = "sim"  # the embedded simulator, sim:SCENARIO
    VIDEO = "video"  # video:PATH, a video file
    ZENOH = "zenoh"  # a robot, or `tracklens sim-robot`, over zenoh
    MCAP = "mcap"  # mcap:PATH, an MCAP file or a ROS 2 bag folder
    DEVICES = "devices"  # local devices: camera:0+laser:/dev/ttyACM0+base:/dev/ttyUSB0


# How --source names each kind (the help, and the error for a text that names none)
SOURCE_USAGE = {
    SourceKind.SIM: "sim, sim:SCENARIO (the simulator; the default)",
    SourceKind.VIDEO: "video:PATH (a video file)",
    SourceKind.ZENOH: "zenoh (a robot, or `tracklens sim-robot`)",
    SourceKind.MCAP: "mcap:PATH (an MCAP file or a ROS 2 bag folder)",
    SourceKind.DEVICES: "local devices (camera:0+laser:/dev/ttyACM0+base:/dev/ttyUSB0)",
}


@dataclass(frozen=True)
class SourceSpec:
    """A parsed `--source` (app.sources.registry.parse_source): its kind and what it names."""

    kind: SourceKind
    target: str  # scenario name, file path, device spec, or "" for zenoh
    label: str = ""  # how the run names it ("" : kind:target, or the kind alone)

    def __str__(self) -> str:
        if self.label:
            return self.label
        return f"{self.kind}:{self.target}" if self.target else str(self.kind)


async def replay(messages: Iterable[M], *, realtime: bool = False) -> AsyncIterator[M]:
    """Hand a finite, timestamp-ordered stream to the loop; paced by stamps when realtime."""
    start_wall: float | None = None
    start_stamp = 0
    for i, message in enumerate(messages):
        if realtime:
            if start_wall is None:
                start_wall, start_stamp = time.monotonic(), message.stamp_ns
            due = start_wall + (message.stamp_ns - start_stamp) * 1e-9
            delay = due - time.monotonic()
            if delay > 0:
                await asyncio.sleep(delay)
                yield message
                continue
        if i % YIELD_EVERY == 0:  # also when realtime falls behind: signals must get through
            await asyncio.sleep(0)
        yield message
