"""The follower's settings and its per-camera inputs: each camera's geometry and pan/tilt
readings, and `FollowConfig`, which the TOML's ``[follow]`` table fills."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from tracklens.pipelines.follow.laser import LaserConfig
from tracklens.pipelines.follow.motion import MotionConfig
from tracklens.pipelines.follow.pantilt import Limits, PanTiltConfig
from tracklens.pipelines.follow.region_growing import GrowConfig
from tracklens.pipelines.follow.steering import SteeringConfig
from tracklens.pipelines.ranges import ranged


@dataclass(frozen=True)
class CameraGeometry:
    camera_id: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    y_m: float  # mount, robot frame (the paper: +-0.175, left positive)
    pan_min: float = math.radians(-100.0)  # rad (the paper's SONY EVI-D30: +-100, -25..+25)
    pan_max: float = math.radians(100.0)
    tilt_min: float = math.radians(-25.0)
    tilt_max: float = math.radians(25.0)
    x_m: float = 0.0

    @property
    def limits(self) -> Limits:
        return Limits(self.pan_min, self.pan_max, self.tilt_min, self.tilt_max)


@dataclass(frozen=True)
class PanTiltReading:
    stamp_ns: int
    camera_id: str
    pan: float  # rad, left positive
    tilt: float  # rad, up positive
    ok: bool = True  # False: the camera has failed (its frames are ignored)


@dataclass(frozen=True)
class FollowConfig:
    # A known colour: its hue range (degrees, counter-clockwise, (350, 10) wraps) and intensity
    # range; both None: learn it from the first moving object.
    known_hue_deg: tuple[float, float] | None = ranged(None, ge=0, le=360)
    known_intensity: tuple[float, float] | None = ranged(None, ge=0, le=255)
    grow: GrowConfig = field(default_factory=GrowConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    pantilt: PanTiltConfig = field(default_factory=PanTiltConfig)
    laser: LaserConfig = field(default_factory=LaserConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)
    # the paper: "the velocity of the robot reduces to half"
    avoid_speed_factor: float = ranged(0.5, ge=0, le=1)
    require_laser: bool = True  # no laser scan (or a stale one): the robot does not move
    # the stale limits (DESIGN.md: no command from data older than 200 ms)
    laser_timeout_s: float = ranged(0.2, gt=0)
    camera_timeout_s: float = ranged(0.2, gt=0)
    # ... and of a head's pan/tilt reading, once it has sent one: the steering angle is its pan
    pan_tilt_timeout_s: float = ranged(0.2, gt=0)
    still_linear: float = 0.02  # m/s: odometry below this (and ...) the robot is still
    still_angular: float = 0.02  # rad/s
    relearn_frames: int = 15  # learned colour: try the last region's box this many frames
    relearn_max_hue_shift_deg: float = 30.0  # ... accepting a new colour this close to the old
    max_range_m: float = ranged(15.0, gt=0)  # triangulations beyond are rejected

    def __post_init__(self) -> None:
        if (self.known_hue_deg is None) != (self.known_intensity is None):
            raise ValueError("known_hue_deg and known_intensity: give both or neither")
