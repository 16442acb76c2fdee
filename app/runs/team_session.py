"""Wiring `run --team`: the team link on the run's zenoh session, the team's messages into the
run's inbox, the team's Rerun layout, and the team's report."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rerun.blueprint as rrb
from tracklens.app import health as h
from tracklens.app.errors import UserError
from tracklens.app.options import RunOptions, ZenohOptions
from tracklens.app.outputs.team_csv import TeamTracksWriter
from tracklens.app.runs.ball import BallSummary
from tracklens.app.runs.ball_session import BallSession, prepare_ball_run
from tracklens.app.runs.team import TeamBallRun, TeamGarbled, TeamHeard, TeamMember
from tracklens.app.sources.request import OpenedSource
from tracklens.app.sources.spec import SourceKind
from tracklens.app.sources.zenoh import ZenohSource
from tracklens.blueprints import team as team_blueprint
from tracklens.blueprints.recorder import Recorder
from tracklens.drivers.team_link import TeamLink, check_robot_name
from tracklens.drivers.team_message import TeamBallMessage, TeamMessageError, read_team_key
from tracklens.drivers.zenoh_link import DEFAULT_ENDPOINT
from tracklens.pipelines.ball.team_fusion import TeamFusion, TeamFusionConfig


class TeamMode:
    """The hooks `prepare_ball_run` calls for a team run."""

    def __init__(
        self,
        robot: str,
        team_out: Path | None,
        members: tuple[str, ...] = (),
        key: bytes | None = None,
    ) -> None:
        self.robot = robot
        self.members = members  # the team's robot names (empty: anyone who joins)
        self.key = key  # the team key: estimates signed and checked (None: not)
        self.team_tracks = TeamTracksWriter(team_out) if team_out is not None else None
        self.link: TeamLink | None = None
        self.run: TeamBallRun | None = None

    def blueprint(self) -> rrb.Blueprint:
        return team_blueprint.blueprint()

    def log_static(self, recording: Recorder) -> None:
        team_blueprint.log_static(recording)

    def messages(self, source: OpenedSource) -> AsyncIterator[object]:
        if source.robot is None:  # prepare_team_run takes zenoh only
            raise UserError("--team needs --source zenoh (the team talks on zenoh)")
        self.link = TeamLink(source.robot.link.session, self.robot, self.key)
        return _team_messages(source.robot, source.messages, self.link, self.members)

    def make_run(self, *args: Any, **kwargs: Any) -> TeamBallRun:
        fusion = TeamFusion(TeamFusionConfig(members=self.members))
        self.run = TeamBallRun(
            *args,
            robot=self.robot,
            link=self.link,
            fusion=fusion,
            team_tracks=self.team_tracks,
            **kwargs,
        )
        return self.run

    def close(self) -> None:
        if self.link is not None:
            self.link.close()
        if self.team_tracks is not None:
            self.team_tracks.close()


async def _team_messages(
    live: ZenohSource,
    messages: AsyncIterator[object],
    link: TeamLink,
    members: tuple[str, ...] = (),
) -> AsyncIterator[object]:
    """The run's messages, with the team's joined into the same inbox once it exists. With
    `members`, another name's messages are counted and dropped here: a flood of them must not
    push the team's own out of the inbox's queue."""
    first = await anext(messages)  # the live source's inbox is made as its stream begins
    inbox = live.inbox
    assert inbox is not None  # made as the source's stream began

    def on_estimate(robot: str, message: TeamBallMessage | TeamMessageError) -> None:
        if members and robot not in members:
            text = live.health.fault("team", h.NOT_OF_THE_TEAM, f"{robot!r}, dropped")
            if text is not None:
                inbox.event(text, "WARN")
        elif isinstance(message, TeamMessageError):
            inbox.push(TeamGarbled(robot, str(message)))
        else:
            inbox.push(TeamHeard(message.stamp_ns, robot, message))

    def on_member(robot: str, alive: bool) -> None:
        inbox.push(TeamMember(robot, alive, time.time_ns()))

    link.join(on_estimate, on_member)
    link.watch_truth(inbox.push)
    yield first
    async for message in messages:
        yield message


@dataclass
class TeamSession:
    ball: BallSession
    mode: TeamMode

    @property
    def spec(self) -> object:
        return self.ball.spec

    async def execute(self) -> BallSummary:
        try:
            return await self.ball.execute()
        finally:
            self.mode.close()
            team_tracks = self.mode.team_tracks
            if team_tracks is not None:
                lost = team_tracks.rows_lost
                self.ball.outputs.health.loss(str(team_tracks.path), "CSV rows lost", lost)

    def report(self, summary: BallSummary) -> None:
        self.ball.report(summary)
        run = self.mode.run
        if run is None:
            return
        team, verdicts = run.team, run.verdicts
        heard = ", ".join(f"{n} {v}" for v, n in sorted(verdicts.items())) or "nothing"
        print(
            f"tracklens: team {self.mode.robot}: sent {team.sent} estimates"
            f" ({team.bytes_sent} bytes, {team.bytes_per_s():.0f} B/s); heard {heard},"
            f" {team.garbled} garbled; own estimate on {team.own_frames} of {team.frames}"
            f" frames, the team's on {team.team_frames}"
        )
        for name, errors in (("own track", team.own_errors), ("with the team", team.team_errors)):
            if errors:
                mean = sum(errors) / len(errors)
                print(
                    f"tracklens: team {self.mode.robot}: error {name}: mean {mean:.3f} m,"
                    f" max {max(errors):.3f} m over {len(errors)} frames"
                )
        for text in team.warnings:
            print(f"tracklens: team {self.mode.robot}: {text}")
        if team.warnings_not_kept:
            print(
                f"tracklens: team {self.mode.robot}: and {team.warnings_not_kept} more warnings"
                " (in the recording's events)"
            )
        for robot, wall_ns in team.departures:
            print(f"tracklens: team {self.mode.robot}: {robot} left at wall {wall_ns / 1e9:.3f} s")
        if self.mode.team_tracks is not None:
            print(f"tracklens: wrote {self.mode.team_tracks.path}")


def prepare_team_run(options: RunOptions) -> TeamSession:
    """One robot's ball run in a team: its estimates shared and its team-mates' fused."""
    team = options.team
    assert team is not None  # the CLI gives team options to --team runs only
    if options.source != SourceKind.ZENOH:
        raise UserError(
            f"--team needs --source zenoh (the team talks on zenoh), not {options.source}"
        )
    if team.robot is None:
        raise UserError("--team needs --robot ID: the robot's name in the team and its namespace")
    if options.pipeline != "ball":
        raise UserError("--team is for the ball pipeline")
    try:
        check_robot_name(team.robot)
    except ValueError as e:
        raise UserError(str(e)) from None
    try:
        for member in team.members:
            check_robot_name(member)
    except ValueError as e:
        raise UserError(f"--team-members: {e}") from None
    if options.zenoh.connect is None and options.zenoh.config is None:
        # a client of the field's router (sim-team's)
        options = dataclasses.replace(options, zenoh=ZenohOptions(connect=DEFAULT_ENDPOINT))
    key = None
    if team.key_file is not None:
        try:
            key = read_team_key(team.key_file)
        except ValueError as e:
            raise UserError(f"--team-key: {e}") from None
    mode = TeamMode(team.robot, team.out, team.members, key)
    try:
        return TeamSession(prepare_ball_run(options, team=mode), mode)
    except BaseException:
        mode.close()
        raise
