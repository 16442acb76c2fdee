"""The odometry both pipelines read: the base's pose and velocity, as the app hands it over."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class OdometryReading:
    """A pose of the base in its odometry frame and its velocity in the robot frame."""

    stamp_ns: int
    x: float
    y: float
    theta: float
    vx: float = 0.0
    vy: float = 0.0
    omega: float = 0.0
