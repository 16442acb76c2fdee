"""A ball run on the simulator with a port that keeps the velocity commands it is sent."""

from __future__ import annotations

from tracklens.app.runs.ball import BallRun
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.messages import VelocityCommand
from tracklens.drivers.sim import BallSimulator
from tracklens.pipelines.ball.pipeline import BallPipeline, BallPipelineConfig


class Port:
    def __init__(self) -> None:
        self.sent: list[VelocityCommand] = []

    def command_velocity(self, command: VelocityCommand) -> None:
        self.sent.append(command)


def ball_run(port: Port) -> tuple[BallRun, BallSimulator]:
    sim = BallSimulator("exp1")
    config = BallPipelineConfig(ball_radius_m=sim.ball_radius_m)
    pipeline = BallPipeline(config, pinhole_from_sim(sim.camera))
    return BallRun(pipeline, "sim:exp1", commands=port), sim
