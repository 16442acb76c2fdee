"""SIGINT and SIGTERM as a request to stop, for the loop's long-running work (a run, the
sim-robot, a recording): the work ends at its next step and closes its outputs itself."""

from __future__ import annotations

import asyncio
import signal
from collections.abc import Iterator
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Set by the first SIGINT or SIGTERM; `name` says which ("SIGINT", "SIGTERM") or None."""

    def __init__(self) -> None:
        self.event = asyncio.Event()
        self.name: str | None = None

    def is_set(self) -> bool:
        return self.event.is_set()

    def _on_signal(self, name: str) -> None:
        self.name = self.name or name
        self.event.set()


@contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """Within the block (in the running loop), a signal sets the StopRequest instead of
    killing the process; the handlers are taken off when the block ends."""
    loop = asyncio.get_running_loop()
    request = StopRequest()
    for sig in SIGNALS:
        loop.add_signal_handler(sig, request._on_signal, sig.name)
    try:
        yield request
    finally:
        for sig in SIGNALS:
            loop.remove_signal_handler(sig)
