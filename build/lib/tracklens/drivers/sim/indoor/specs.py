"""The follower robot's sensors (paper 2): two pan/tilt cameras and a planar laser.

Robot frame: x forward, y left, z up, origin on the floor under the centre of the base.
Angles in radians: pan left positive, tilt up positive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PanTiltCameraSpec:
    """One pan/tilt camera: a pinhole (no distortion) whose optical centre sits on the pan and
    tilt axes at (x_m, y_m, z_m) in the robot frame; at pan = tilt = 0 it looks along +x."""

    camera_id: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    x_m: float
    y_m: float
    z_m: float
    pan_limits: tuple[float, float]
    tilt_limits: tuple[float, float]
    pan_rate: float
    tilt_rate: float
    fps: float = 30.0

    def camera_matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def hfov_rad(self) -> float:
        return 2.0 * math.atan(self.width / 2 / self.fx)


@dataclass(frozen=True)
class LaserSpec:
    """A planar scan at z_m: beam i at angle_min + i * angle_increment in the robot frame, from
    (x_m, 0, z_m)."""

    x_m: float
    angle_min: float
    angle_increment: float
    beams: int
    range_max: float
    rate_hz: float
    z_m: float = 0.30
    range_sigma_m: float = 0.01

    def angles(self) -> np.ndarray:
        return self.angle_min + self.angle_increment * np.arange(self.beams)


# SONY EVI-D30 at its wide end: about 48 degrees horizontal at 320x240.
_FX = 360.0  # 2 atan(160 / 360) = 47.9 degrees
_PAN = (math.radians(-100.0), math.radians(100.0))
_TILT = (math.radians(-25.0), math.radians(25.0))


def _camera(camera_id: str, y_m: float) -> PanTiltCameraSpec:
    return PanTiltCameraSpec(
        camera_id=camera_id,
        width=320,
        height=240,
        fx=_FX,
        fy=_FX,
        cx=159.5,
        cy=119.5,
        x_m=0.10,
        y_m=y_m,
        z_m=0.60,
        pan_limits=_PAN,
        tilt_limits=_TILT,
        pan_rate=math.radians(80.0),
        tilt_rate=math.radians(50.0),
    )


LEFT_CAMERA = _camera("left", 0.175)
RIGHT_CAMERA = _camera("right", -0.175)
LASER = LaserSpec(
    x_m=0.20,
    angle_min=-math.pi / 2,
    angle_increment=math.pi / 180,
    beams=181,
    range_max=30.0,
    rate_hz=20.0,
)

# The base (ATRV-Jr like skid steer).
ROBOT_LENGTH_M = 0.55
ROBOT_WIDTH_M = 0.40
MAX_SPEED = 1.0  # m/s, |v|
MAX_TURN_RATE = 1.5  # rad/s, |omega|
MAX_ACCEL = 1.0  # m/s^2
MAX_TURN_ACCEL = 3.0  # rad/s^2
ODOM_RATE_HZ = 50.0
