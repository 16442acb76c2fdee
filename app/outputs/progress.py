"""Progress of long work on stderr: messages per stream, the rate, the time elapsed."""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Iterable, Iterator
from typing import TextIO, TypeVar

T = TypeVar("T")


class Progress:
    """One status line, redrawn at most every `every_s` on a terminal; elsewhere (a log, CI) a
    plain line every `log_every_s`."""

    def __init__(
        self,
        label: str,
        out: TextIO | None = None,
        *,
        every_s: float = 0.5,
        log_every_s: float = 5.0,
        total: int | None = None,
    ) -> None:
        self.label = label
        self.total = total
        self.out = sys.stderr if out is None else out  # the stream of now, not of the import
        self.counts: Counter[str] = Counter()
        self._tty = self.out.isatty()
        self._every_s = every_s if self._tty else log_every_s
        self._start = time.monotonic()
        self._drawn = self._start

    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self._start

    def count(self, stream: str, n: int = 1) -> None:
        self.counts[stream] += n
        now = time.monotonic()
        if now - self._drawn >= self._every_s:
            self._drawn = now
            self._draw()

    def line(self) -> str:
        elapsed = max(self.elapsed_s, 1e-9)
        total = sum(self.counts.values())
        streams = ", ".join(f"{name} {n}" for name, n in sorted(self.counts.items()))
        of = f" of {self.total} ({total / max(self.total, 1):.0%})" if self.total else ""
        return (
            f"{self.label}: {elapsed:6.1f} s, {total}{of} messages ({total / elapsed:.0f}/s)"
            f"{': ' + streams if streams else ''}"
        )

    def _draw(self) -> None:
        end = "\r" if self._tty else "\n"
        self.out.write(self.line() + end)
        self.out.flush()

    def done(self) -> None:
        self.out.write(self.line() + "\n")
        self.out.flush()


def counted(messages: Iterable[T], progress: Progress) -> Iterator[T]:
    """The same messages, each counted by its stream as it passes; the final line at the end."""
    from tracklens.app.sources.live import stream_of

    for message in messages:
        progress.count(stream_of(message))
        yield message
    progress.done()
