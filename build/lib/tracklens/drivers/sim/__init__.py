"""The embedded simulator for the ball tracker (paper 1): an MSL field seen by the robot's fixed,
pitched camera, black robots, a ball of any hue, lighting drift, sensor noise, noisy odometry,
and exact ground truth.

Independent of ``pipelines`` and ``app`` on purpose (its own projection code)."""

from .camera import DEFAULT_CAMERA, SimCamera
from .scenarios import DEFAULT_SCENARIO, SCENARIOS, ScenarioInfo
from .simulator import BALL_RADIUS_M, CAMERA_ID, BallSimulator
from .still import StillFrame, render_still
from .truth import BallTruth

__all__ = [
    "BALL_RADIUS_M",
    "CAMERA_ID",
    "DEFAULT_CAMERA",
    "DEFAULT_SCENARIO",
    "SCENARIOS",
    "BallSimulator",
    "BallTruth",
    "ScenarioInfo",
    "SimCamera",
    "StillFrame",
    "render_still",
]
