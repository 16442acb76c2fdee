"""How uncertain a robot's dead-reckoned pose is: its 3x3 covariance, grown by each odometry
increment (first-order propagation of x' = x + R(theta) d, theta' = theta + dtheta).

Each increment (d, dtheta), taken in the old robot frame, is given random-walk noise whose
variance grows with the motion, as wheel odometry's does:

    var(d_x) = var(d_y) = translation_var_per_m |d|,   var(dtheta) = rotation_var_per_rad |dtheta|
                                                                     + rotation_var_per_m |d|

A robot whose field pose comes from a localisation system instead would give its covariance
directly; this model is for the odometry-only case (the simulator's robots start at their true
field pose, so their odometry pose is the field pose plus drift).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tracklens.pipelines.ball.tracker import pose_delta, rotation
from tracklens.pipelines.odometry import OdometryReading

_DR = np.array([[0.0, -1.0], [1.0, 0.0]])


@dataclass(frozen=True)
class PoseDriftConfig:
    initial_position_sigma: float = 0.02  # m, how well the start pose is known
    initial_heading_sigma: float = math.radians(1.0)
    translation_var_per_m: float = 0.03**2  # m^2 per metre driven
    rotation_var_per_rad: float = math.radians(1.5) ** 2  # rad^2 per radian turned
    rotation_var_per_m: float = math.radians(1.0) ** 2  # rad^2 per metre driven


class PoseDrift:
    """The latest odometry pose and its covariance; feed it every odometry reading in order."""

    def __init__(self, config: PoseDriftConfig | None = None) -> None:
        self.config = config or PoseDriftConfig()
        c = self.config
        self.cov = np.diag(
            [c.initial_position_sigma**2, c.initial_position_sigma**2, c.initial_heading_sigma**2]
        )
        self.last: OdometryReading | None = None

    def on_odometry(self, reading: OdometryReading) -> None:
        if self.last is not None and reading.stamp_ns > self.last.stamp_ns:
            self.cov = self._grown(self.last, reading)
        self.last = reading

    def _grown(self, old: OdometryReading, new: OdometryReading) -> np.ndarray:
        c = self.config
        d, dtheta = pose_delta(old, new)
        dist = math.hypot(d[0], d[1])
        R = rotation(old.theta)
        F = np.eye(3)
        F[:2, 2] = R @ _DR @ d  # the heading error swings the step
        G = np.zeros((3, 3))
        G[:2, :2] = R
        G[2, 2] = 1.0
        q = np.diag(
            [
                c.translation_var_per_m * dist,
                c.translation_var_per_m * dist,
                c.rotation_var_per_rad * abs(dtheta) + c.rotation_var_per_m * dist,
            ]
        )
        cov = F @ self.cov @ F.T + G @ q @ G.T
        return 0.5 * (cov + cov.T)
