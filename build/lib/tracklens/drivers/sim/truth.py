"""Ground truth for one camera frame."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .ball import BallView


@dataclass(frozen=True)
class BallTruth:
    """Exact ground truth for one camera frame; emitted as a message right after its
    CameraFrame (same stamp)."""

    stamp_ns: int
    frame: int  # camera frame index, 0-based
    x_m: float  # ball centre in the TRUE robot frame at the frame's time, metres
    y_m: float
    vx: float  # the ball's world velocity expressed in that robot frame, m/s
    vy: float
    u: float  # pixel projection of the ball centre (may lie outside the image; nan if behind)
    v: float
    radius_px: float  # equal-area radius of the exact silhouette ellipse, px (0 if behind)
    visible_fraction: float  # 0..1 of the silhouette visible (in the image, not occluded)
    robot_x: float  # true robot pose in the field frame
    robot_y: float
    robot_theta: float

    @property
    def distance_m(self) -> float:
        """Ground distance from the robot's centre to the ball's centre."""
        return math.hypot(self.x_m, self.y_m)

    @property
    def bearing_rad(self) -> float:
        """Bearing of the ball in the robot frame, left positive."""
        return math.atan2(self.y_m, self.x_m)


def make_truth(
    stamp_ns: int,
    frame: int,
    robot: tuple[float, float, float],
    ball_xy: tuple[float, float],
    ball_vel: tuple[float, float],
    view: BallView,
) -> BallTruth:
    x, y, th = robot
    c, s = math.cos(th), math.sin(th)
    dx, dy = ball_xy[0] - x, ball_xy[1] - y
    vx, vy = ball_vel
    return BallTruth(
        stamp_ns=stamp_ns,
        frame=frame,
        x_m=c * dx + s * dy,
        y_m=-s * dx + c * dy,
        vx=c * vx + s * vy,
        vy=-s * vx + c * vy,
        u=view.u,
        v=view.v,
        radius_px=view.radius_px,
        visible_fraction=view.visible_fraction,
        robot_x=x,
        robot_y=y,
        robot_theta=math.atan2(s, c),
    )
