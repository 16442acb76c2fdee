"""A ball run on the simulator with a port that keeps the velocity commands it is sent (Port),
or each with the time it came (TimedPort)."""

from __future__ import annotations

import time
from collections.abc import Callable

from tracklens.app.runs.ball import BallRun
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.messages import VelocityCommand
from tracklens.drivers.sim import BallSimulator
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline


class Port:
    def __init__(self) -> None:
        self.sent: list[VelocityCommand] = []

    def command_velocity(self, command: VelocityCommand) -> None:
        self.sent.append(command)


class TimedPort:
    """Keeps (clock(), command) for each command: by default the monotonic clock in seconds;
    ``TimedPort(clock=time.time_ns)`` for the wall clock in ns, as a live input is stamped."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self.clock = clock
        self.sent: list[tuple[float, VelocityCommand]] = []

    def command_velocity(self, command: VelocityCommand) -> None:
        self.sent.append((self.clock(), command))


def ball_run(port: Port | TimedPort) -> tuple[BallRun, BallSimulator]:
    sim = BallSimulator("exp1")
    config = BallPipelineConfig(ball_radius_m=sim.ball_radius_m)
    pipeline = BallPipeline(config, pinhole_from_sim(sim.camera))
    return BallRun(pipeline, "sim:exp1", commands=port), sim
