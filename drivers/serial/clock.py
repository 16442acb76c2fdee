"""A device's millisecond counter mapped to the host clock."""

from __future__ import annotations

from collections.abc import Callable

RESET_MS = 1000  # a step back this large is a restarted counter, not a sample read late


class DeviceClock:
    """Maps a device's wrapping millisecond counter to host nanoseconds.

    The offset is host time minus device time at the sample read soonest after it was made:
    the smallest seen so far. A line waits in the port's buffer before it is read (the first
    ones most, queued up before the port was opened), never less than no time, so the smallest
    offset is the truest, and a stamp never lands after the moment its line was read. Stamps
    follow the device's own counter (unwrapped modulo ``wrap_ms``), so jitter in when the host
    reads a line does not move them. Drift between the two clocks is not corrected. A counter
    that steps back more than `RESET_MS` was reset (the device restarted): the mapping starts
    again, or every later stamp would lag by the counter's old value.
    """

    def __init__(self, clock: Callable[[], int], *, wrap_ms: int) -> None:
        self._clock = clock
        self._wrap_ms = wrap_ms
        self._offset_ns: int | None = None
        self._last_ms = 0
        self._unwrapped_ms = 0

    def to_host_ns(self, device_ms: int) -> int:
        if self._offset_ns is not None:
            step = (device_ms - self._last_ms) % self._wrap_ms
            if step > self._wrap_ms // 2:  # a sample a little older than the last one
                step -= self._wrap_ms
            if step < -RESET_MS:
                self._offset_ns = None  # the device restarted: mapped afresh, as at first
            else:
                self._unwrapped_ms += step
        if self._offset_ns is None:
            self._unwrapped_ms = device_ms
        self._last_ms = device_ms
        offset_ns = self._clock() - self._unwrapped_ms * 1_000_000
        if self._offset_ns is None or offset_ns < self._offset_ns:
            self._offset_ns = offset_ns
        return self._offset_ns + self._unwrapped_ms * 1_000_000
