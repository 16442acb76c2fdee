"""The one loop every run goes through: a source's messages handed to a run until the source
ends, the run is done, or SIGINT/SIGTERM arrives; and what a run and a prepared session are.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import AsyncIterator
from typing import Protocol, TypeVar

from tracklens.app.signals import stop_on_signals
from tracklens.drivers.messages import CameraFrame


class SourceError(Exception):
    """The source's data does not fit the configuration (for example the frame size)."""


class SummaryLike(Protocol):
    """What run() records on any run's summary."""

    wall_s: float
    interrupted: str | None


S = TypeVar("S", bound=SummaryLike)
S_co = TypeVar("S_co", bound=SummaryLike, covariant=True)


class Run(Protocol[S_co]):
    """What run() drives: a BallRun (or a team's), a FollowRun, or both's BothRuns."""

    @property
    def summary(self) -> S_co: ...

    @property
    def done(self) -> bool: ...

    def handle(self, message: object) -> None: ...

    def finish(self) -> None: ...


class Session(Protocol[S]):
    """A prepared run, as the CLI drives it: the ball's, the follower's, a team's or both's
    (app.runs). `report` takes the summary `execute` returned."""

    @property
    def spec(self) -> object: ...

    async def execute(self) -> S: ...

    def report(self, summary: S) -> None: ...


async def run(run: Run[S], messages: AsyncIterator[object]) -> S:
    """Drive the run until the source ends, --frames is reached, or SIGINT/SIGTERM arrives."""
    start = time.perf_counter()
    with stop_on_signals() as stop:
        finishing = False
        try:
            async for message in messages:
                if stop.is_set() or (run.done and isinstance(message, CameraFrame)):
                    break
                run.handle(message)
            finishing = True
            run.finish()
        except BaseException:
            if not finishing:  # an error (or a cancel) ends the run: the robot is stopped first
                with contextlib.suppress(Exception):
                    run.finish()
            raise
        finally:
            run.summary.wall_s = time.perf_counter() - start
            run.summary.interrupted = stop.name
    return run.summary
