"""Input checks between a source and a run: a bad sensor message is counted and told, never run.

The pipelines stay pure and trust their inputs; these checks make that safe. Per stream (a
camera, the odometry, the laser, a pan/tilt unit): the stamp must move forward (a stamp that
goes backwards or repeats is dropped) and, live, not be ahead of the local clock
(`app.sources.time_sanity`; a live run's ticks are re-stamped from the admitted stamps); odometry
must be finite, a scan must have at least one finite range and the length of the stream's
first scan, an image must be non-empty BGR uint8, and of its camera's size where the run
configured one (a size learned from a first frame would let one rogue frame blind the camera:
the ball run checks its frames against its camera itself). A message that fails is replaced by
the event that tells it (when Health says it is worth telling), else, live, by a tick (a stream
refused over and over holds the inbox's ticks back, and the run's watchdog must still run),
else by nothing.
"""

from __future__ import annotations

import math
from collections.abc import AsyncIterable, AsyncIterator, Iterable, Iterator, Mapping
from typing import TypeVar

import numpy as np
from tracklens.app import health as h
from tracklens.app.health import Health
from tracklens.app.sources.live import LinkEvent, Tick, stream_of
from tracklens.app.sources.time_sanity import Rebased, Refused, TimeSanity
from tracklens.drivers.messages import (
    SENSOR_MESSAGES,
    CameraFrame,
    LaserScan,
    Message,
    Odometry,
    PanTiltState,
)
from tracklens.pipelines.follow.laser import echoes
from tracklens.pipelines.follow.pantilt import Limits

T = TypeVar("T")

# Odometry no robot gives: finite, but its square overflows the tracker's covariance (1e160 m
# raised OverflowError in the ball's run) or turns its state to NaN (1e100 m)
MAX_ODOMETRY_M = 1e5
MAX_ODOMETRY_SPEED = 100.0  # m/s, and rad/s
MAX_ODOMETRY_THETA = 1e6  # rad: an unwrapped heading may grow, not this far
# Scans in a row of one other length that make it the laser's (5 s at 10 Hz): the first scan
# sets the length, and a bad first one (a rogue publisher's, 1 range) refused every real scan
# after it; a burst of cut scans (a second of them) is still refused
LENGTH_VOTES = 50
# A pan/tilt reading this far beyond its head's limits is no reading (a pan of 100 rad spun the
# follower at its full turn rate); within it, a head that overshoots a little still counts.
HEAD_MARGIN_RAD = math.radians(10.0)


def out_of_bounds(odometry: Odometry) -> bool:
    """Whether finite odometry holds a value no robot gives (`MAX_ODOMETRY_M` and the others)."""
    o = odometry
    return (
        max(abs(o.x), abs(o.y)) > MAX_ODOMETRY_M
        or max(abs(o.vx), abs(o.vy), abs(o.omega)) > MAX_ODOMETRY_SPEED
        or abs(o.theta) > MAX_ODOMETRY_THETA
    )


def check_stream(message: object) -> str:
    """The stream a message is checked on: a camera, a pan/tilt unit, or the message's type."""
    if isinstance(message, PanTiltState):
        return f"pan_tilt/{message.camera_id}"
    return stream_of(message)


class InputChecks:
    """Checks sensor messages in arrival order; other messages (truth, ticks, events) pass."""

    def __init__(
        self,
        health: Health,
        *,
        frame_sizes: Mapping[str, tuple[int, int]] | None = None,
        head_limits: Mapping[str, Limits] | None = None,
        time: TimeSanity | None = None,
    ) -> None:
        self.health = health
        self._sizes = dict(frame_sizes or {})  # camera_id -> (width, height), as configured
        self._head_limits = dict(head_limits or {})  # camera_id -> its head's, as configured
        self.time = time or TimeSanity()
        self.events: list[LinkEvent] = []  # told by a check that let its message through
        self.newest_ns = 0  # the newest good stamp (where the run's summary goes on the timeline)
        self._scan_length: dict[str, int] = {}
        self._other_length: dict[str, tuple[int, int]] = {}  # stream -> (length, scans in a row)

    def problem(self, message: Message) -> tuple[str, str] | None:
        """(fault kind, detail) of a bad message, or None; a good one sets its stream's state."""
        stream = check_stream(message)
        content = self._content_problem(message, stream)
        if content is not None:
            return content
        stamp = message.stamp_ns
        verdict = self.time.judge(stream, stamp)
        if isinstance(verdict, Refused):
            return verdict.kind, verdict.detail
        if isinstance(verdict, Rebased):
            text = self.health.fault(stream, h.TIME_REBASED, verdict.detail)
            if text is not None:
                self.events.append(LinkEvent(stamp, text, "WARN"))
        self.newest_ns = max(self.newest_ns, stamp)
        if isinstance(message, LaserScan):
            self._scan_length.setdefault(stream, len(message.ranges))
        return None

    def _content_problem(self, message: Message, stream: str) -> tuple[str, str] | None:
        if isinstance(message, Odometry):
            values = (message.x, message.y, message.theta, message.vx, message.vy, message.omega)
            if not all(math.isfinite(v) for v in values):
                return h.NON_FINITE, f"odometry {values}"
            if out_of_bounds(message):
                return h.OUT_OF_BOUNDS, f"odometry {values}"
        elif isinstance(message, LaserScan):
            ranges = np.asarray(message.ranges)
            if ranges.size == 0:
                return h.EMPTY_MESSAGE, "a scan with no ranges"
            expected = self._scan_length.get(stream)
            if expected is not None and ranges.size != expected:
                if not self._voted(stream, ranges.size, message.stamp_ns):
                    return h.SCAN_WRONG_LENGTH, f"{ranges.size} ranges, the laser gives {expected}"
            else:
                self._other_length.pop(stream, None)
            if not echoes(ranges, message.range_max).any():
                # read as "all clear", a scan with no return would drive the robot blind
                return h.SCAN_NO_RETURNS, (
                    f"none of its {ranges.size} ranges is a return"
                    f" (finite, > 0 and < range_max {message.range_max:g})"
                )
        elif isinstance(message, CameraFrame):
            return self._image_problem(message)
        elif isinstance(message, PanTiltState) and message.ok:
            return self._head_problem(message)
        return None

    def _head_problem(self, state: PanTiltState) -> tuple[str, str] | None:
        pan, tilt = state.pan, state.tilt
        if not (math.isfinite(pan) and math.isfinite(tilt)):
            return h.NON_FINITE, f"pan {pan}, tilt {tilt}"
        lim = self._head_limits.get(state.camera_id)
        if lim is None:
            return None
        m = HEAD_MARGIN_RAD
        if not (
            lim.pan_min - m <= pan <= lim.pan_max + m
            and lim.tilt_min - m <= tilt <= lim.tilt_max + m
        ):
            return h.OUT_OF_BOUNDS, (
                f"pan {math.degrees(pan):.1f} deg, tilt {math.degrees(tilt):.1f} deg: the head"
                f" turns {math.degrees(lim.pan_min):.0f}..{math.degrees(lim.pan_max):.0f} and"
                f" tilts {math.degrees(lim.tilt_min):.0f}..{math.degrees(lim.tilt_max):.0f}"
            )
        return None

    def _voted(self, stream: str, length: int, stamp_ns: int) -> bool:
        """Whether this scan of another length is the `LENGTH_VOTES`th in a row: its length is
        the laser's from now on (said in an event)."""
        other, run = self._other_length.get(stream, (length, 0))
        run = run + 1 if other == length else 1
        if run < LENGTH_VOTES:
            self._other_length[stream] = (length, run)
            return False
        del self._other_length[stream]
        old = self._scan_length[stream]
        self._scan_length[stream] = length
        text = f"{stream}: {run} scans in a row of {length} ranges: now its length (was {old})"
        self.events.append(LinkEvent(stamp_ns, text, "WARN"))
        return True

    def _image_problem(self, frame: CameraFrame) -> tuple[str, str] | None:
        image = frame.image
        if image.size == 0:
            return h.EMPTY_MESSAGE, f"an image of shape {image.shape}"
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            return h.WRONG_ENCODING, f"{image.dtype} {image.shape}, not BGR uint8 (h, w, 3)"
        expected = self._sizes.get(frame.camera_id)
        height, width = image.shape[:2]
        if expected is not None and (width, height) != expected:
            return h.WRONG_SIZE, f"{width}x{height}, the camera gives {expected[0]}x{expected[1]}"
        return None

    def admit(self, message: T) -> T | Tick | LinkEvent | None:
        """The message if it is good; else the event telling its fault, or (not worth telling)
        a tick, or None. A live run's tick is re-stamped with the clock of the admitted stamps;
        a refused live message is a tick on that clock, since it held the inbox's own back."""
        if isinstance(message, Tick) and self.time.live:
            now = self.time.now_ns()
            return message if now is None else Tick(now)
        if not isinstance(message, SENSOR_MESSAGES):
            return message
        problem = self.problem(message)
        if problem is None:
            return message
        kind, detail = problem
        text = self.health.fault(check_stream(message), kind, detail)
        if text is not None:
            return LinkEvent(self._trusted_ns(message), text, "WARN")
        now = self.time.now_ns() if self.time.live else None
        return None if now is None else Tick(now)

    def _trusted_ns(self, refused: Message) -> int:
        """When a refused message's event happened: by the admitted stamps, never its own
        (a stamp from 2038 must not move the run's clock)."""
        now = self.time.now_ns() if self.time.live else None
        if now is not None:
            return now
        return self.newest_ns or refused.stamp_ns


def checked_sync(messages: Iterable[T], checks: InputChecks) -> Iterator[T | Tick | LinkEvent]:
    """`messages` with the bad ones replaced by their events (for tests and benchmarks)."""
    for message in messages:
        admitted = checks.admit(message)
        yield from _told(checks)
        if admitted is not None:
            yield admitted


async def checked(
    messages: AsyncIterable[T], checks: InputChecks
) -> AsyncIterator[T | Tick | LinkEvent]:
    """A run's source with the bad messages replaced by their events."""
    async for message in messages:
        admitted = checks.admit(message)
        for event in _told(checks):
            yield event
        if admitted is not None:
            yield admitted


def _told(checks: InputChecks) -> list[LinkEvent]:
    """The events the checks told while letting a message through (taken once)."""
    events, checks.events = checks.events, []
    return events
