"""What a scenario tells the app, and the ground truth the simulator emits."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class TargetColour:
    """The colour of a garment in the paper's HSI terms: H in 0..360 (as OpenCV hue * 2),
    I = (R + G + B) / 3 in 0..255, as rendered on a typical lit, vertical face."""

    hue_deg: float
    intensity: float


@dataclass(frozen=True)
class FollowScenarioInfo:
    name: str
    description: str
    duration_s: float
    target: TargetColour  # the colour the follower is meant to track (the shirt)
    known_colour: bool  # True: the pipeline is given ``target``; False: it learns it from motion
    failing_camera: str | None = None
    fail_at_s: float | None = None


@dataclass(frozen=True)
class CameraTruth:
    camera_id: str
    target_mask: np.ndarray = field(repr=False)  # bool HxW: visible pixels of the shirt
    visible_fraction: float  # of the shirt's projected area (unoccluded, unbounded image)
    failed: bool


@dataclass(frozen=True)
class FollowTruth:
    """Emitted right after each frame pair (same stamp)."""

    stamp_ns: int
    frame: int
    target_x_m: float  # torso centre in the TRUE robot frame
    target_y_m: float
    target_distance_m: float
    target_bearing_rad: float
    robot_x: float  # true pose in the world
    robot_y: float
    robot_theta: float
    clearance_m: float  # robot footprint to the nearest wall, furniture or cone (not the person)
    collided: bool  # the footprint touched an obstacle since the previous frame
    cameras: tuple[CameraTruth, CameraTruth]
