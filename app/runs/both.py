"""`run --pipeline both`: the two papers' trackers at once, in one recording with a tab each.

Each pipeline gets its own source, as a run of its own would (on the simulator: the ball's MSL
field and the follower's corridor, each its default scenario unless `--scenario` names one of
its own; on a robot or a recording: the same source twice, each taking the streams it needs).
Their messages are handed to their runs as they come; both log into one Rerun recording through
one sink. On a robot only the follower commands the base: two pipelines must not both steer.
"""

from __future__ import annotations

import argparse
import asyncio
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tracklens.app.outputs.rerun_sink import RerunSink
from tracklens.app.runs.ball import BallRun, RunSummary, run
from tracklens.blueprints.archetypes import tabbed_blueprint
from tracklens.blueprints.items import ItemLog
from tracklens.blueprints.video import FrameLogger
from tracklens.drivers.messages import CameraFrame

if TYPE_CHECKING:
    from tracklens.app.runs.ball_session import BallSession
    from tracklens.app.runs.follow import FollowRun, FollowSummary
    from tracklens.app.runs.follow_session import FollowSession

BALL, FOLLOW = "ball", "follow"


@dataclass(frozen=True)
class Routed:
    """A message for one of the two runs."""

    to: str
    message: Any


@dataclass
class BothSummary:
    ball: RunSummary
    follow: FollowSummary
    wall_s: float = 0.0
    interrupted: str | None = None


class BothRuns:
    """The two runs behind the one-run interface of `app.runs.ball.run`."""

    def __init__(self, ball_run: BallRun, follow_run: FollowRun) -> None:
        self.runs: dict[str, BallRun | FollowRun] = {BALL: ball_run, FOLLOW: follow_run}
        self.summary = BothSummary(ball_run.summary, follow_run.summary)

    @property
    def done(self) -> bool:
        return all(r.done for r in self.runs.values())

    def handle(self, routed: Routed) -> None:
        target = self.runs[routed.to]
        if not (target.done and isinstance(routed.message, CameraFrame)):
            target.handle(routed.message)

    def finish(self) -> None:
        for r in self.runs.values():
            r.finish()


async def merged(streams: dict[str, AsyncIterator], runs: BothRuns) -> AsyncIterator[Routed]:
    """Both streams' messages as they come, each routed to its run, until both streams end
    or both runs are done."""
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
            else:
                yield routed
    finally:
        for task in tasks:
            task.cancel()


def tracks_path(path: Path | None, pipeline: str) -> Path | None:
    """Each pipeline's CSV of `--tracks-out PATH`: PATH's stem with `-ball` or `-follow`."""
    return None if path is None else path.with_name(f"{path.stem}-{pipeline}{path.suffix}")


def _one(args: argparse.Namespace, pipeline: str, scenario: str | None) -> argparse.Namespace:
    """The arguments of one pipeline's own run, its Rerun outputs off (the shared ones are
    here); its CSV named after it."""
    return argparse.Namespace(
        **{
            **vars(args),
            "pipeline": pipeline,
            "scenario": scenario,
            "no_rerun": True,
            "tracks_out": tracks_path(args.tracks_out, pipeline),
            "serve": False,
            "spawn": False,
            "connect": None,
        }
    )


def _scenarios(args: argparse.Namespace) -> tuple[str | None, str | None]:
    from tracklens.drivers.sim import SCENARIOS
    from tracklens.drivers.sim.indoor import FOLLOW_SCENARIOS

    name = args.scenario
    if name is not None and name not in SCENARIOS and name not in FOLLOW_SCENARIOS:
        from tracklens.app.errors import UserError

        known = ", ".join([*SCENARIOS, *FOLLOW_SCENARIOS])
        raise UserError(f"unknown scenario '{name}' (known: {known})")
    return (name if name in SCENARIOS else None), (name if name in FOLLOW_SCENARIOS else None)


@dataclass
class BothSession:
    ball: BallSession  # its outputs off
    follow: FollowSession  # its outputs off
    runs: BothRuns
    sink: RerunSink | None
    save: Path | None

    @property
    def spec(self) -> str:
        return f"{self.ball.spec} and {self.follow.spec}"

    async def execute(self) -> BothSummary:
        from tracklens.app.runs.ball_session import close_outputs, count_sink_losses, finish_outputs

        streams = {BALL: self.ball.messages, FOLLOW: self.follow.messages}
        start = time.perf_counter()
        try:
            summary = await run(self.runs, merged(streams, self.runs))
        finally:
            finish_outputs(self.ball, self.runs.runs[BALL].summary.frames)
            finish_outputs(self.follow, self.runs.runs[FOLLOW].summary.frames)
            if self.sink is not None:  # the shared sink's losses, in the ball's report
                count_sink_losses(self.ball.checks.health, self.sink)
            close_outputs(None, self.sink)
        for part in (summary.ball, summary.follow):
            part.wall_s, part.interrupted = time.perf_counter() - start, summary.interrupted
        return summary

    def report(self, summary: BothSummary) -> None:
        from tracklens.app.outputs.viewing import report_drops

        self.ball.report(summary.ball)
        self.follow.report(summary.follow)
        report_drops(self.sink)
        if self.save is not None:
            print(f"tracklens: wrote {self.save}; open it with: rerun {self.save}")


def prepare_both_run(args: argparse.Namespace) -> BothSession:
    from tracklens.app.runs.ball_session import (
        is_live,
        open_run_recording,
        prepare_ball_run,
    )
    from tracklens.app.runs.follow_session import prepare_follow_run
    from tracklens.blueprints import ball as ball_blueprint
    from tracklens.blueprints import follow as follow_blueprint

    ball_scenario, follow_scenario = _scenarios(args)
    ball = prepare_ball_run(_one(args, BALL, ball_scenario))
    follow = prepare_follow_run(_one(args, FOLLOW, follow_scenario))
    ball.ball_run.commands = None  # the follower steers; the ball pipeline only watches
    runs = BothRuns(ball.ball_run, follow.follow_run)
    blueprint = tabbed_blueprint(ball_blueprint.ball_view(), follow_blueprint.follow_view())
    recording = open_run_recording(args, ball.spec, blueprint, {"follow_source": str(follow.spec)})
    sink = None
    if recording is not None:
        frames = FrameLogger(args.video)
        follow_run = follow.follow_run
        pipeline = ball.ball_run.pipeline
        ball_blueprint.log_static(recording, pipeline.camera, frames, pipeline.config.ball_radius_m)
        follow_blueprint.log_static(recording, follow.sectors, frames, follow_run.layouts)
        live = is_live(args, ball.spec) or is_live(args, follow.spec)
        sink = RerunSink(recording, ItemLog(frames), lossless=not live)  # each item logs itself
        ball.ball_run.sink = sink
        follow_run.sink = sink
    save = None if args.no_rerun else args.save
    return BothSession(ball, follow, runs, sink, save)
