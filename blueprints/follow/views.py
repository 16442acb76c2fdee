"""What the app hands over besides the pipeline's result (no drivers types here)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tracklens.blueprints.scene import Intrinsics


@dataclass(frozen=True)
class CameraLayout:
    """A pan/tilt camera as drawn: image size, its mount on the robot (the pan and tilt axes'
    centre, m, robot frame) and its intrinsics (px; None: the 3-D view draws no frustum)."""

    camera_id: str
    width: int
    height: int
    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0
    intrinsics: Intrinsics | None = None


@dataclass(frozen=True)
class SectorLayout:
    """The laser's three sectors (angles from the robot's x axis, left positive, degrees) and the
    safety distance, as the pipeline splits them (`pipelines.follow.laser.LaserConfig`)."""

    front_deg: tuple[float, float] = (-30.0, 30.0)
    left_deg: tuple[float, float] = (30.0, 90.0)
    right_deg: tuple[float, float] = (-90.0, -30.0)
    safety_m: float = 0.40
    height_m: float = 0.30  # the scan plane's height above the ground


@dataclass(frozen=True)
class LaserView:
    """One scan's finite returns in the robot frame (m), (N, 2)."""

    points: np.ndarray


@dataclass(frozen=True)
class FollowTruthView:
    """The simulator's truth for a step. Target in the robot frame (m) from its distance and
    bearing; clearance: nearest obstacle to the robot's body (m); visible: per camera 0..1."""

    target_distance_m: float
    target_bearing_rad: float
    clearance_m: float
    collided: bool
    visible: dict[str, float]


DEFAULT_SECTORS = SectorLayout()
