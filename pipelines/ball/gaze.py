"""Turning to keep the ball ahead: the command a tracked ball gives the base (beyond paper 1).

The paper tracks the ball and stops there; a robot that acts on the track needs a command. This
is the smallest one that closes the loop: turn in place towards the track's bearing,
proportionally, limited, with a dead band so a centred ball gives a still robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class GazeConfig:
    gain_per_s: float = 1.5  # turn rate per radian of bearing
    max_turn_rate: float = 1.0  # rad/s
    dead_band_rad: float = math.radians(2.0)


def turn_rate(x_m: float, y_m: float, config: GazeConfig) -> float:
    """omega = clip(k * bearing) for a ball at (x, y) in the robot frame; 0 inside the band."""
    bearing = math.atan2(y_m, x_m)
    if not abs(bearing) >= config.dead_band_rad:  # NaN too: clipped, it was a full-rate turn
        return 0.0
    limit = config.max_turn_rate
    return max(-limit, min(limit, config.gain_per_s * bearing))
