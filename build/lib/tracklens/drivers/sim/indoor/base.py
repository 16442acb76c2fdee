"""The skid-steer base and the pan/tilt heads: commanded velocities and angles, rate limits.

The base follows (v, omega) commands with acceleration limits, |v| <= MAX_SPEED and
|omega| <= MAX_TURN_RATE, integrated exactly (arcs) over sub-steps of at most 5 ms. A step
that would make the footprint overlap an obstacle is not taken: the base stops there (and the
contact is reported). Lateral command components are ignored (a skid steer cannot strafe).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .specs import MAX_ACCEL, MAX_SPEED, MAX_TURN_ACCEL, MAX_TURN_RATE, PanTiltCameraSpec

SUBSTEP_S = 0.005
Pose = tuple[float, float, float]


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _toward(x: float, target: float, step: float) -> float:
    return target if abs(target - x) <= step else x + math.copysign(step, target - x)


def arc(pose: Pose, v: float, w: float, dt: float) -> Pose:
    """Exact pose after moving at constant (v, w) for dt."""
    x, y, th = pose
    if abs(w) < 1e-9:
        return x + v * dt * math.cos(th), y + v * dt * math.sin(th), th
    th1 = th + w * dt
    r = v / w
    return (
        x + r * (math.sin(th1) - math.sin(th)),
        y - r * (math.cos(th1) - math.cos(th)),
        _wrap(th1),
    )


class SkidSteerBase:
    def __init__(self, pose: Pose, blocked: Callable[[Pose], bool]) -> None:
        self.pose: Pose = pose
        self.v = 0.0
        self.w = 0.0
        self.cmd_v = 0.0
        self.cmd_w = 0.0
        self.contact = False  # latched: a step was refused since the flag was last cleared
        self._blocked = blocked

    def command(self, v: float, w: float) -> None:
        self.cmd_v = max(-MAX_SPEED, min(MAX_SPEED, float(v)))
        self.cmd_w = max(-MAX_TURN_RATE, min(MAX_TURN_RATE, float(w)))

    def advance(self, dt: float, check: bool = True) -> None:
        """Integrate over dt; ``check=False`` skips the contact test (the caller knows the
        footprint cannot reach an obstacle within dt)."""
        n = max(1, math.ceil(dt / SUBSTEP_S - 1e-9))
        h = dt / n
        for _ in range(n):
            v0, w0 = self.v, self.w
            self.v = _toward(v0, self.cmd_v, MAX_ACCEL * h)
            self.w = _toward(w0, self.cmd_w, MAX_TURN_ACCEL * h)
            vm, wm = 0.5 * (v0 + self.v), 0.5 * (w0 + self.w)
            if vm == 0.0 and wm == 0.0:
                continue
            nxt = arc(self.pose, vm, wm, h)
            if check and self._blocked(nxt):
                self.v = self.w = 0.0
                self.contact = True
            else:
                self.pose = nxt

    @property
    def velocity(self) -> tuple[float, float, float]:
        return self.v, 0.0, self.w


class PanTiltHead:
    """Slews at its rates towards the commanded angles, clamped to its limits."""

    def __init__(self, spec: PanTiltCameraSpec) -> None:
        self.spec = spec
        self.pan = 0.0
        self.tilt = 0.0
        self.cmd_pan = 0.0
        self.cmd_tilt = 0.0

    def command(self, pan: float, tilt: float) -> None:
        s = self.spec
        self.cmd_pan = max(s.pan_limits[0], min(s.pan_limits[1], float(pan)))
        self.cmd_tilt = max(s.tilt_limits[0], min(s.tilt_limits[1], float(tilt)))

    def advance(self, dt: float) -> None:
        self.pan = _toward(self.pan, self.cmd_pan, self.spec.pan_rate * dt)
        self.tilt = _toward(self.tilt, self.cmd_tilt, self.spec.tilt_rate * dt)
