"""`run --pipeline both`: the two papers' trackers at once, in one recording with a tab each.

Each pipeline gets its own source, as a run of its own would (on the simulator: the ball's MSL
field and the follower's corridor, each its default scenario unless `--scenario` names one of
its own; on a robot or a recording: the same source twice, each taking the streams it needs).
Their messages are handed to their runs as they come; both log into one Rerun recording through
one sink. On a robot only the follower commands the base: two pipelines must not both steer.
"""

from __future__ import annotations

import asyncio
import dataclasses
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rerun as rr
from tracklens.app.errors import UserError
from tracklens.app.options import RunOptions
from tracklens.app.outputs.recording import open_run_sink
from tracklens.app.outputs.rerun_sink import RerunSink
from tracklens.app.outputs.viewing import report_drops, report_written
from tracklens.app.runs.ball import BallSummary
from tracklens.app.runs.ball_session import BallSession, prepare_ball_run
from tracklens.app.runs.follow import FollowSummary
from tracklens.app.runs.follow_session import FollowSession, prepare_follow_run
from tracklens.app.runs.loop import Run, run
from tracklens.app.runs.session import count_sink_losses
from tracklens.app.sources.registry import is_live, parse_source
from tracklens.blueprints import ball as ball_blueprint
from tracklens.blueprints import follow as follow_blueprint
from tracklens.blueprints.archetypes import tabbed_blueprint
from tracklens.blueprints.ball import paths as ball_paths
from tracklens.blueprints.follow import paths as follow_paths
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.sim import DEFAULT_SCENARIO, SCENARIOS
from tracklens.drivers.sim.indoor import DEFAULT_FOLLOW_SCENARIO, FOLLOW_SCENARIOS

BALL, FOLLOW = "ball", "follow"
PATHS = {BALL: ball_paths, FOLLOW: follow_paths}  # each pipeline's entity tree and events


@dataclass(frozen=True)
class Routed:
    """A message for one of the two runs."""

    to: str
    message: object


@dataclass
class BothSummary:
    ball: BallSummary
    follow: FollowSummary
    wall_s: float = 0.0
    interrupted: str | None = None


class BothRuns:
    """The two runs behind the one-run interface of `app.runs.loop.run`."""

    def __init__(self, ball_run: Run[BallSummary], follow_run: Run[FollowSummary]) -> None:
        self.runs: dict[str, Run[Any]] = {BALL: ball_run, FOLLOW: follow_run}
        self.summary = BothSummary(ball_run.summary, follow_run.summary)

    @property
    def done(self) -> bool:
        return all(r.done for r in self.runs.values())

    def handle(self, message: object) -> None:
        if not isinstance(message, Routed):  # only `merged` feeds this run
            raise TypeError(f"both runs take Routed messages, not {type(message).__name__}")
        target = self.runs[message.to]
        if not (target.done and isinstance(message.message, CameraFrame)):
            target.handle(message.message)

    def finish(self) -> None:
        for r in self.runs.values():
            r.finish()


@dataclass(frozen=True)
class Ended:
    """A sink item: one pipeline's tree cleared where its source ended and the other's runs on,
    so that its tab does not show its last frame as the present one."""

    root: str

    def log_to(self, rec: Any, frames: object) -> None:
        rec.log(self.root, rr.Clear(recursive=True))


async def merged(
    streams: dict[str, AsyncIterator],
    runs: BothRuns,
    on_end: Callable[[str], None] | None = None,
) -> AsyncIterator[Routed]:
    """Both streams' messages as they come, each routed to its run, until both streams end
    or both runs are done; `on_end` is told of a stream that ends before the other."""
    queue: asyncio.Queue = asyncio.Queue(maxsize=64)
    ended = object()

    async def pump(name: str, stream: AsyncIterator) -> None:
        async for message in stream:
            await queue.put(Routed(name, message))
        await queue.put(Routed(name, ended))

    tasks = [asyncio.create_task(pump(n, s)) for n, s in streams.items()]
    running = len(tasks)
    try:
        while running and not runs.done:
            routed = await queue.get()
            if routed.message is ended:
                running -= 1
                if running and on_end is not None:
                    on_end(routed.to)
            else:
                yield routed
    finally:
        for task in tasks:
            task.cancel()


def tracks_path(path: Path | None, pipeline: str) -> Path | None:
    """Each pipeline's CSV of `--tracks-out PATH`: PATH's stem with `-ball` or `-follow`."""
    return None if path is None else path.with_name(f"{path.stem}-{pipeline}{path.suffix}")


def _one(options: RunOptions, pipeline: str, scenario: str | None) -> RunOptions:
    """The options of one pipeline's own run: its own scenario, its Rerun outputs off (the
    shared ones are here), its CSV named after it; --camera-config is the ball's camera."""
    outputs = dataclasses.replace(
        options.outputs,
        rerun=False,
        serve=False,
        spawn=False,
        connect=(),
        tracks_out=tracks_path(options.outputs.tracks_out, pipeline),
    )
    sim = dataclasses.replace(options.sim, scenario=scenario)
    camera_config = options.camera_config if pipeline == BALL else None
    return dataclasses.replace(
        options, pipeline=pipeline, sim=sim, outputs=outputs, camera_config=camera_config
    )


def _scenarios(options: RunOptions) -> tuple[str | None, str | None]:
    name = options.sim.scenario
    if name is not None and name not in SCENARIOS and name not in FOLLOW_SCENARIOS:
        known = ", ".join([*SCENARIOS, *FOLLOW_SCENARIOS])
        raise UserError(f"unknown scenario '{name}' (known: {known})")
    return (name if name in SCENARIOS else None), (name if name in FOLLOW_SCENARIOS else None)


@dataclass
class BothSession:
    ball: BallSession  # logs into the shared recording
    follow: FollowSession  # logs into the shared recording
    runs: BothRuns
    sink: RerunSink | None  # the shared one

    @property
    def spec(self) -> str:
        return f"{self.ball.spec} and {self.follow.spec}"

    async def execute(self) -> BothSummary:
        streams = {BALL: self.ball.messages, FOLLOW: self.follow.messages}
        start = time.perf_counter()
        try:
            summary = await run(self.runs, merged(streams, self.runs, self._ended))
        finally:
            self.ball.outputs.finish(self.runs.runs[BALL].summary.frames)
            self.follow.outputs.finish(self.runs.runs[FOLLOW].summary.frames)
            if self.sink is not None:  # the shared sink's losses, in the ball's report
                count_sink_losses(self.ball.outputs.health, self.sink)
                for name, paths in PATHS.items():
                    frame, stamp = self._last(name)
                    self._session(name).outputs.health.log_to(self.sink, frame, stamp, paths.EVENTS)
                self.sink.close()
        for part in (summary.ball, summary.follow):
            part.wall_s, part.interrupted = time.perf_counter() - start, summary.interrupted
        return summary

    def _session(self, name: str) -> BallSession | FollowSession:
        return self.ball if name == BALL else self.follow

    def _last(self, name: str) -> tuple[int, int]:
        """(frame, stamp) of a pipeline's last frame, on the timelines the two share."""
        session = self._session(name)
        return max(self.runs.runs[name].summary.frames - 1, 0), session.outputs.checks.newest_ns

    def _ended(self, name: str) -> None:
        """One pipeline's source ended while the other's runs on: its views are cleared on the
        next frame, and its events say why."""
        if self.sink is None:
            return
        frame, stamp = self._last(name)
        paths = PATHS[name]
        self.sink.submit(frame + 1, stamp + 1, Ended(paths.ROOT))
        text = f"{name}: its source ended after frame {frame}"
        self.sink.event(frame + 1, stamp + 1, text, entity=paths.EVENTS)

    def report(self, summary: BothSummary) -> None:
        self.ball.report(summary.ball)
        self.follow.report(summary.follow)
        report_drops(self.sink)
        report_written(self.sink)


def prepare_both_run(options: RunOptions) -> BothSession:
    ball_scenario, follow_scenario = _scenarios(options)
    ball_options = _one(options, BALL, ball_scenario)
    follow_options = _one(options, FOLLOW, follow_scenario)
    try:
        ball_spec = parse_source(options.source, ball_scenario or DEFAULT_SCENARIO)
        follow_spec = parse_source(options.source, follow_scenario or DEFAULT_FOLLOW_SCENARIO)
    except ValueError as e:
        raise UserError(str(e)) from None
    blueprint = tabbed_blueprint(ball_blueprint.ball_view(), follow_blueprint.follow_view())
    live = is_live(options, ball_spec) or is_live(options, follow_spec)
    properties = {"follow_source": str(follow_spec)}
    shared = open_run_sink(options, ball_spec, blueprint, properties, live=live)
    try:  # the shared recording is open: a run that cannot be prepared closes it again
        # the follower steers; the ball pipeline only watches (two pipelines must not both steer)
        ball = prepare_ball_run(ball_options, shared=shared, steers=False)
        try:
            follow = prepare_follow_run(follow_options, shared=shared)
        except BaseException:
            ball.outputs.close()
            raise
    except BaseException:
        if shared is not None:  # no frame was run: no empty recording is left behind
            shared.sink.close()
            for path in shared.recording.files:
                path.unlink(missing_ok=True)
        raise
    runs = BothRuns(ball.run, follow.run)
    return BothSession(ball, follow, runs, None if shared is None else shared.sink)
