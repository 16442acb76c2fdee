"""Live sources into the loop: the newest frame wins, a short queue for the rest, and ticks.

Messages arrive on other threads (zenoh callbacks, serial and camera readers) and are handed to
the asyncio loop with `call_soon_threadsafe` (DESIGN.md, Runtime). Per camera only the newest
frame is kept: a frame that waits is a frame too late, and each one replaced is counted as
dropped. Every other stream keeps a short bounded queue (the oldest is dropped, and counted).
What is waiting is handed on in stamp order, so odometry is applied before the frame it precedes.

When no sensor message arrives, a `Tick` comes every `tick_s` carrying the sensors' clock as
it must be now (the newest sensor stamp plus the wall time since it arrived), so a run's
watchdog can stop the robot when its inputs go stale even though no message says so. Other
messages (a team-mate's estimates, link events) neither hold the ticks off nor set the clock:
a silent robot whose team-mates talk on still stops.
"""

from __future__ import annotations

import asyncio
import time
from collections import Counter, deque
from collections.abc import AsyncIterator
from dataclasses import dataclass

from tracklens.app.sources.time_sanity import FUTURE_TOLERANCE_NS
from tracklens.drivers.messages import SENSOR_MESSAGES, CameraFrame

QUEUE_LENGTH = 32
TICK_S = 0.05


@dataclass(frozen=True, slots=True)
class Tick:
    """No message for a while: the sensors' clock now, estimated (ns)."""

    stamp_ns: int


@dataclass(frozen=True, slots=True)
class LinkEvent:
    """Something about a link rather than a sensor: a peer appeared or went away, a bad sample."""

    stamp_ns: int
    text: str
    level: str = "INFO"


def stream_of(message: object) -> str:
    """The stream a message belongs to, for queues and counts: `frame/<camera>` or its type."""
    if isinstance(message, CameraFrame):
        return frame_stream(message.camera_id)
    return type(message).__name__


def frame_stream(camera_id: str) -> str:
    """A camera's stream, as `stream_of` names its frames."""
    return f"frame/{camera_id}"


class LiveInbox:
    """Thread-safe `push` from anywhere; `async for` in the loop's task."""

    def __init__(
        self,
        loop: asyncio.AbstractEventLoop,
        *,
        queue_length: int = QUEUE_LENGTH,
        tick_s: float = TICK_S,
    ) -> None:
        self._loop = loop
        self._queue_length = queue_length
        self._tick_s = tick_s
        self._frames: dict[str, CameraFrame] = {}
        self._queues: dict[str, deque[object]] = {}
        self._ready = asyncio.Event()
        self._closed = False
        self._clock_offset_ns: int | None = None  # sensor stamp minus monotonic at arrival
        self._sensor_ns = time.monotonic_ns()  # when the last sensor message (or tick) came
        self.received: Counter[str] = Counter()
        self.dropped: Counter[str] = Counter()

    # --- any thread ---------------------------------------------------------------------------

    def push(self, message: object) -> None:
        self._loop.call_soon_threadsafe(self._accept, message, time.monotonic_ns())

    def event(self, text: str, level: str = "INFO") -> None:
        self._loop.call_soon_threadsafe(self._accept_event, text, level)

    def close(self) -> None:
        """End the stream (the loop's `async for` finishes once what is waiting is handed on)."""
        self._loop.call_soon_threadsafe(self._close)

    # --- the loop's thread ----------------------------------------------------------------

    def sensor_now_ns(self) -> int:
        if self._clock_offset_ns is None:
            return time.time_ns()
        return time.monotonic_ns() + self._clock_offset_ns

    def _accept(self, message: object, arrived_ns: int) -> None:
        stream = stream_of(message)
        if not isinstance(message, LinkEvent):
            self.received[stream] += 1
        if isinstance(message, SENSOR_MESSAGES):
            self._sensor_ns = arrived_ns
            stamp = message.stamp_ns
            if stamp - time.time_ns() <= FUTURE_TOLERANCE_NS:
                self._clock_offset_ns = stamp - arrived_ns  # a stamp from the future moves nothing
        if isinstance(message, CameraFrame):
            if message.camera_id in self._frames:
                self.dropped[stream] += 1
            self._frames[message.camera_id] = message
        else:
            queue = self._queues.setdefault(stream, deque())
            if len(queue) >= self._queue_length:
                queue.popleft()
                self.dropped[stream] += 1
            queue.append(message)
        self._ready.set()

    def _accept_event(self, text: str, level: str) -> None:
        self._accept(LinkEvent(self.sensor_now_ns(), text, level), time.monotonic_ns())

    def _close(self) -> None:
        self._closed = True
        self._ready.set()

    def _take(self) -> list[object]:
        waiting: list[object] = list(self._frames.values())
        self._frames.clear()
        for queue in self._queues.values():
            waiting.extend(queue)
            queue.clear()
        waiting.sort(key=lambda m: getattr(m, "stamp_ns", 0))
        return waiting

    async def __aiter__(self) -> AsyncIterator[object]:
        while True:
            try:
                await asyncio.wait_for(self._ready.wait(), self._tick_s)
            except TimeoutError:
                self._sensor_ns = time.monotonic_ns()
                yield Tick(self.sensor_now_ns())
                continue
            self._ready.clear()
            for message in self._take():
                yield message
            if self._closed:
                return
            if time.monotonic_ns() - self._sensor_ns >= self._tick_s * 1e9:
                self._sensor_ns = time.monotonic_ns()  # other messages kept coming: tick anyway
                yield Tick(self.sensor_now_ns())
