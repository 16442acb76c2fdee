"""Steering from the pan angle, paper 2 section 2.3, eq. (1): |y| = |x| tan(phi).

x is the robot's forward velocity and y the "steering velocity": the sideways velocity that
would point the robot's motion at the target, seen at the angle phi. A skid-steer base has no
sideways velocity, so we realise y as a turn rate that brings the heading round to phi over a
look-ahead distance L: omega = y / L = v tan(phi) / L, with the forward speed scaled by
v = v_max cos(phi). Together omega = v_max sin(phi) / L: bounded for any phi (at 90 degrees
the robot turns on the spot at v_max / L), and the robot slows in sharp turns instead of
sweeping wide past obstacles. Clipped to `max_angular`.

Beyond the paper, with a triangulated range (triangulation.py) the forward speed is held to a
following distance: full speed at `follow_m` or beyond, linearly down to 0 at `stop_m`, 0
closer; the turn rate does not depend on it, so a robot that has stopped close to the target
still turns to face it. Without a range, the paper's constant speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracklens.pipelines.ranges import ranged


@dataclass(frozen=True)
class SteeringConfig:
    max_linear: float = ranged(0.9, gt=0)  # m/s
    max_angular: float = ranged(1.2, gt=0)  # rad/s
    look_ahead_m: float = ranged(0.7, gt=0)  # L
    follow_m: float = 1.2  # triangulated range at and beyond which the speed is full
    stop_m: float = 0.8  # ... and at which the robot stops

    def __post_init__(self) -> None:
        if not self.stop_m < self.follow_m:  # else full speed up to follow_m, then a hard stop
            raise ValueError(
                f"stop_m ({self.stop_m:g}) must be less than follow_m ({self.follow_m:g})"
            )


def distance_factor(distance_m: float | None, config: SteeringConfig) -> float:
    if distance_m is None:
        return 1.0
    if distance_m >= config.follow_m:
        return 1.0
    if distance_m <= config.stop_m:
        return 0.0
    return (distance_m - config.stop_m) / (config.follow_m - config.stop_m)


def steer(phi: float, distance_m: float | None, config: SteeringConfig) -> tuple[float, float]:
    """(forward velocity m/s, turn rate rad/s, left positive) towards a target at angle phi."""
    phi = max(-math.pi / 2.0, min(math.pi / 2.0, phi))
    v = config.max_linear * math.cos(phi) * distance_factor(distance_m, config)
    omega = config.max_linear * math.sin(phi) / config.look_ahead_m
    omega = max(-config.max_angular, min(config.max_angular, omega))
    return max(0.0, v), omega
