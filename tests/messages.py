"""Sensor messages with nothing in them but a stamp, for tests of the live plumbing: odometry at
rest at the origin, a 2x2 black camera frame."""

from __future__ import annotations

import numpy as np
from tracklens.drivers.messages import CameraFrame, Odometry


def odometry(stamp_ns: int) -> Odometry:
    return Odometry(stamp_ns, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def frame(stamp_ns: int, camera: str = "ball") -> CameraFrame:
    return CameraFrame(stamp_ns, camera, np.zeros((2, 2, 3), np.uint8))
