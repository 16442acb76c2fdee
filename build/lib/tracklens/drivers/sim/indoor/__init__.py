"""The indoor world for the target follower (paper 2), closed loop: a lab and an L corridor,
furniture, traffic cones, a person walking a scripted path (the shirt is the target), and a
skid-steer robot with two pan/tilt cameras, a planar laser and odometry.

Independent of ``pipelines`` and ``app``; reuses the ball simulator's camera pose, clipping,
polygon fill, lighting drift, sensor noise and odometry model."""

from .colours import hsi
from .info import CameraTruth, FollowScenarioInfo, FollowTruth, TargetColour
from .scenarios import DEFAULT_FOLLOW_SCENARIO, FOLLOW_SCENARIOS
from .simulator import FollowSimulator
from .specs import LASER, LEFT_CAMERA, RIGHT_CAMERA, LaserSpec, PanTiltCameraSpec

__all__ = [
    "DEFAULT_FOLLOW_SCENARIO",
    "FOLLOW_SCENARIOS",
    "LASER",
    "LEFT_CAMERA",
    "RIGHT_CAMERA",
    "CameraTruth",
    "FollowScenarioInfo",
    "FollowSimulator",
    "FollowTruth",
    "LaserSpec",
    "PanTiltCameraSpec",
    "TargetColour",
    "hsi",
]
