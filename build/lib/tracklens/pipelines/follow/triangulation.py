"""The target's range and bearing from the two pan angles: beyond paper 2 (its future work).

Each camera's ray towards the target's centroid has the azimuth pan + the centroid's angle off
the optical axis (`centroid_azimuth`, exact for a pan-then-tilt head: the camera is turned by
pan about the robot's z axis, then by tilt about its own horizontal axis). The cameras sit at
(x_m, y_m) in the robot frame (the paper: 0.35 m apart, y = +-0.175). The two rays are
intersected in the ground plane; None when they do not meet in front of both cameras, are
near parallel, or meet beyond `max_range_m`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TargetFix:
    x: float  # m, robot frame (x forward, y left)
    y: float
    distance_m: float  # from the robot's origin
    bearing: float  # rad, left positive


def centroid_azimuth(
    pan: float, tilt: float, u: float, v: float, fx: float, fy: float, cx: float, cy: float
) -> float:
    """Azimuth (rad, left positive) in the robot frame of the ray through pixel (u, v)."""
    left = -(u - cx) / fx
    forward = math.cos(tilt) + ((v - cy) / fy) * math.sin(tilt)
    return pan + math.atan2(left, forward)


def triangulate(
    left_xy: tuple[float, float],
    left_azimuth: float,
    right_xy: tuple[float, float],
    right_azimuth: float,
    max_range_m: float = 15.0,
    min_angle_rad: float = 1e-3,
) -> TargetFix | None:
    """Where the two rays meet, or None (see the module docstring)."""
    ax, ay = math.cos(left_azimuth), math.sin(left_azimuth)
    bx, by = math.cos(right_azimuth), math.sin(right_azimuth)
    det = ax * (-by) - ay * (-bx)  # [a, -b] [t, s]' = right - left
    if abs(det) < math.sin(min_angle_rad):
        return None
    dx, dy = right_xy[0] - left_xy[0], right_xy[1] - left_xy[1]
    t = (dx * (-by) - dy * (-bx)) / det
    s = (ax * dy - ay * dx) / det
    if t <= 0.0 or s <= 0.0:
        return None
    x, y = left_xy[0] + t * ax, left_xy[1] + t * ay
    distance = math.hypot(x, y)
    if x <= 0.0 or distance > max_range_m:
        return None
    return TargetFix(x, y, distance, math.atan2(y, x))
