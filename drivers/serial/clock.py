"""A device's millisecond counter mapped to the host clock."""

from __future__ import annotations

from collections.abc import Callable

RESET_MS = 1000  # a step back this large is a restarted counter, not a sample read late
# A sample that lowers the offset by more than this, followed by one that steps back in device
# time, was a glitch (a counter read ahead, line noise past the checksum): the offset returns.
JUMP_NS = 100_000_000


class DeviceClock:
    """Maps a device's wrapping millisecond counter to host nanoseconds.

    The offset is host time minus device time at the sample read soonest after it was made:
    the smallest seen so far. A line waits in the port's buffer before it is read (the first
    ones most, queued up before the port was opened), never less than no time, so the smallest
    offset is the truest, and a stamp never lands after the moment its line was read. Stamps
    follow the device's own counter (unwrapped modulo ``wrap_ms``), so jitter in when the host
    reads a line does not move them. Drift between the two clocks is not corrected. A counter
    that steps back more than `RESET_MS` was reset (the device restarted): the mapping starts
    again, or every later stamp would lag by the counter's old value. A sample that lowered the
    offset by more than `JUMP_NS` and is followed by one earlier in device time was a glitch:
    its offset is undone (kept, one such line stamped every later one that much older). A
    backlog drained at once lowers it as much, but the samples after it go on forward.
    """

    def __init__(self, clock: Callable[[], int], *, wrap_ms: int) -> None:
        self._clock = clock
        self._wrap_ms = wrap_ms
        self._offset_ns: int | None = None
        self._last_ms = 0
        self._unwrapped_ms = 0
        self._before_jump_ns: int | None = None  # the offset before the last sample lowered it

    def to_host_ns(self, device_ms: int) -> int:
        if self._offset_ns is not None:
            step = (device_ms - self._last_ms) % self._wrap_ms
            if step > self._wrap_ms // 2:  # a sample a little older than the last one
                step -= self._wrap_ms
            if step < -RESET_MS:
                self._offset_ns = None  # the device restarted: mapped afresh, as at first
            else:
                self._unwrapped_ms += step
                if step < 0 and self._before_jump_ns is not None:
                    self._offset_ns = self._before_jump_ns  # the sample before was a glitch
            self._before_jump_ns = None
        if self._offset_ns is None:
            self._unwrapped_ms = device_ms
        self._last_ms = device_ms
        offset_ns = self._clock() - self._unwrapped_ms * 1_000_000
        if self._offset_ns is not None and offset_ns < self._offset_ns - JUMP_NS:
            self._before_jump_ns = self._offset_ns
        if self._offset_ns is None or offset_ns < self._offset_ns:
            self._offset_ns = offset_ns
        return self._offset_ns + self._unwrapped_ms * 1_000_000
