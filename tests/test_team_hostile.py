"""Hostile team-mates at the app: another name's estimates dropped before the inbox, and no
state kept per spoofed name."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Callable

import numpy as np
from tracklens.app import health as h
from tracklens.app.health import Health
from tracklens.app.runs.team import WARNINGS_KEPT, TeamBallRun, TeamHeard
from tracklens.app.runs.team_session import _team_messages
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import BallSimulator
from tracklens.drivers.team_message import TeamBallMessage
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.team_fusion import TeamFusion, TeamFusionConfig


def estimate(stamp_ns: int, px: float = 1.0) -> TeamBallMessage:
    P = np.diag([0.01, 0.01, 0.1, 0.1])
    return TeamBallMessage(
        1, stamp_ns, "tracking", np.array([px, 0, 0, 0.0]), P, (0, 0, 0), P[:3, :3]
    )


class FakeInbox:
    def __init__(self) -> None:
        self.pushed: list[object] = []
        self.events: list[str] = []

    def push(self, message: object) -> None:
        self.pushed.append(message)

    def event(self, text: str, level: str = "INFO") -> None:
        self.events.append(text)


class FakeLive:
    def __init__(self) -> None:
        self.inbox = FakeInbox()
        self.health = Health()


class FakeLink:
    def join(self, on_estimate: Callable, on_member: Callable) -> None:
        self.on_estimate = on_estimate

    def watch_truth(self, on_truth: Callable) -> None:
        pass


def test_with_members_another_names_estimates_never_reach_the_inbox():
    """40 from an intruder pushed a member's one out of the inbox's 32-long queue."""
    live, link = FakeLive(), FakeLink()

    async def robot() -> AsyncIterator[object]:
        yield "first"

    async def heard() -> list[object]:
        messages = _team_messages(live, robot(), link, members=("robot2",))  # type: ignore[arg-type]
        assert await anext(messages) == "first"
        for k in range(40):
            link.on_estimate("intruder", estimate(k))
        link.on_estimate("robot2", estimate(50))
        return live.inbox.pushed

    pushed = asyncio.run(heard())
    assert [m.robot for m in pushed] == ["robot2"]  # type: ignore[attr-defined]
    assert live.health.fault_count("team", h.NOT_OF_THE_TEAM) == 40
    assert live.inbox.events == [
        "not of the team on team: 'intruder', dropped",
        "not of the team on team: 10 so far",
    ]


def team_run(members: tuple[str, ...] = ()) -> TeamBallRun:
    sim = BallSimulator("exp1")
    pipeline = BallPipeline(
        BallPipelineConfig(ball_radius_m=sim.ball_radius_m), pinhole_from_sim(sim.camera)
    )
    fusion = TeamFusion(TeamFusionConfig(members=members))
    return TeamBallRun(pipeline, "sim:exp1", robot="robot1", link=None, fusion=fusion)


def test_spoofed_names_keep_no_state_and_the_warnings_kept_are_bounded():
    run = team_run(members=("robot2",))
    for k in range(5000):
        run.handle(TeamHeard(0, f"r{k}", estimate(0)))
    assert run.health.fault_count("team", h.NOT_OF_THE_TEAM) == 5000
    assert run.team.warnings == [] and len(run.summary.events) == 4  # the 1st, 10th, 100th, 1000th
    run = team_run()
    run.fusion.reference = None
    for k in range(200):  # each name once, each estimate beyond the field: rejected
        run.handle(TeamHeard(0, f"r{k}", estimate(0, px=5e3)))
    assert len(run.team.warnings) == WARNINGS_KEPT
    assert run.team.warnings_not_kept == 200 - WARNINGS_KEPT
    assert run.team.warnings[0].startswith("team estimate from r0 rejected: state")
