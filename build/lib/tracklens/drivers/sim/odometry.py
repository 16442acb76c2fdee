"""Wheel odometry with realistic drift.

Each 30 ms increment (dx, dy, dtheta), taken in the previous true robot frame, is corrupted by
a per-run scale error (about 1 %, fixed for the run) and by zero-mean noise whose variance grows
with the motion (a random walk: ~2 cm per sqrt(metre), ~1 degree per sqrt(radian)), then
integrated. A robot that does not move reports exactly no motion. Reported velocities are the
true ones, scaled, plus a little white noise. The odometry frame is the field frame at start.
"""

from __future__ import annotations

import math

import numpy as np
from tracklens.drivers.messages import Odometry

TRANS_VAR_PER_M = 0.02**2  # m^2 per metre travelled
ROT_VAR_PER_RAD = math.radians(1.0) ** 2  # rad^2 per radian turned
ROT_VAR_PER_M = math.radians(0.5) ** 2  # rad^2 per metre travelled
SCALE_SIGMA = 0.01
VEL_SIGMA = 0.01  # m/s
OMEGA_SIGMA = 0.01  # rad/s


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class OdometryModel:
    def __init__(self, rng: np.random.Generator, start: tuple[float, float, float]) -> None:
        self.rng = rng
        self.scale_t = 1.0 + SCALE_SIGMA * float(rng.standard_normal())
        self.scale_r = 1.0 + SCALE_SIGMA * float(rng.standard_normal())
        self.pose = list(start)
        self.prev_true: tuple[float, float, float] | None = None

    def step(
        self,
        stamp_ns: int,
        true_pose: tuple[float, float, float],
        true_vel: tuple[float, float, float],
    ) -> Odometry:
        """true_vel is (vx, vy, omega) in the robot frame."""
        if self.prev_true is not None:
            px, py, pth = self.prev_true
            c, s = math.cos(pth), math.sin(pth)
            ddx, ddy = true_pose[0] - px, true_pose[1] - py
            dx, dy = c * ddx + s * ddy, -s * ddx + c * ddy
            dth = _wrap(true_pose[2] - pth)
            dist = math.hypot(dx, dy)
            n = self.rng.standard_normal(3)
            st = math.sqrt(TRANS_VAR_PER_M * dist)
            sr = math.sqrt(ROT_VAR_PER_RAD * abs(dth) + ROT_VAR_PER_M * dist)
            dx = dx * self.scale_t + st * n[0]
            dy = dy * self.scale_t + st * n[1]
            dth = dth * self.scale_r + sr * n[2]
            ox, oy, oth = self.pose
            # the increment is the chord in the previous frame: exact without noise
            cm, sm = math.cos(oth), math.sin(oth)
            self.pose = [ox + cm * dx - sm * dy, oy + sm * dx + cm * dy, _wrap(oth + dth)]
        self.prev_true = true_pose
        vn = self.rng.standard_normal(3)
        return Odometry(
            stamp_ns=stamp_ns,
            x=self.pose[0],
            y=self.pose[1],
            theta=self.pose[2],
            vx=true_vel[0] * self.scale_t + VEL_SIGMA * float(vn[0]),
            vy=true_vel[1] * self.scale_t + VEL_SIGMA * float(vn[1]),
            omega=true_vel[2] * self.scale_r + OMEGA_SIGMA * float(vn[2]),
        )
