"""The loop every run goes through: an error in a run's handling still finishes the run (its
stop is sent) before the error ends it."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from dataclasses import dataclass, field

import pytest
from tracklens.app.runs.loop import run


@dataclass
class Summary:
    wall_s: float = 0.0
    interrupted: str | None = None


@dataclass
class FailingRun:
    """Handles messages until the one named `bad`, which raises; records `finish`."""

    bad: int
    summary: Summary = field(default_factory=Summary)
    handled: list[int] = field(default_factory=list)
    finished: int = 0

    @property
    def done(self) -> bool:
        return False

    def handle(self, message: object) -> None:
        if message == self.bad:
            raise OverflowError("a message the pipeline did not survive")
        self.handled.append(int(message))  # type: ignore[call-overload]

    def finish(self) -> None:
        self.finished += 1


async def numbers(n: int) -> AsyncIterator[int]:
    for k in range(n):
        yield k


def test_a_run_that_raises_is_finished_before_the_error_ends_it() -> None:
    failing = FailingRun(bad=3)
    with pytest.raises(OverflowError):
        asyncio.run(run(failing, numbers(10)))
    assert failing.handled == [0, 1, 2]
    assert failing.finished == 1  # its stop sent, once


def test_a_run_that_ends_is_finished_once() -> None:
    whole = FailingRun(bad=-1)
    summary = asyncio.run(run(whole, numbers(5)))
    assert whole.handled == [0, 1, 2, 3, 4] and whole.finished == 1
    assert summary.wall_s > 0.0
