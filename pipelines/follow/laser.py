"""Laser sectors and the four avoidance rules, paper 2 section 4 (figure 7).

The scan is split into front, left and right sectors (angles from the robot's x axis, left
positive; defaults: front +-30 degrees, left 30..90, right -90..-30) and each reports how close
its nearest return comes to the robot; NaN, inf, zero, negative and >= range_max returns (no
echo) are ignored, an empty sector is inf. The lateral projections (rule 3) are |r sin(theta)|
of the left and right sectors' nearest points.

Departure: the paper compares raw ranges with its 40 cm "safety distance from the robot". A range
is measured from the laser on the robot's centre line, 20 cm from its sides, so an obstacle
beside the robot at a 40 cm range is 20 cm from its body. Here a return's distance is measured
from the robot's outline (a rectangle behind the laser, `half_width_m` either side), which is
what the safety distance is about; and a rule fires early by the distance the robot covers in
`reaction_s` at its speed (the next scan, then the base reversing its turn), so that the
clearance itself stays above 40 cm. Beyond the paper, returns within `target_radius_m` of the
target's triangulated place are the target's legs, not an obstacle (the paper's rule 4 assumes
the robot stopped before it got that close; a margin that grows with speed would not).

The rules, with the 40 cm safety distance and the 20 cm half width; half speed while
avoiding (the caller halves the speed):
1. obstacle on the right (right < 40 cm): turn left until right > 40 cm;
2. obstacle on the left: turn right until left > 40 cm;
3. obstacles on both sides: if both lateral projections are > 20 cm go straight through,
   else turn right until left > 40 cm;
4. obstacle in front: turn right until left > 40 cm.
Priority when several hold: 4, 3, 1, 2 (front first: it is the one the robot drives into).
"Until": a rule, once fired, holds until its own exit condition, not merely until its trigger
clears. Departure: rules 3 (turning) and 4 also need the front clear to exit: turning right
from a front obstacle, the left distance is often already > 40 cm at the first scan, and the
paper's exit would end the turn before it began.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tracklens.pipelines.follow.result import LaserSectors
from tracklens.pipelines.ranges import ranged


def echoes(ranges: np.ndarray, range_max: float) -> np.ndarray:
    """Which ranges are returns: finite, more than 0 and less than range_max (the others are
    no echo)."""
    r = np.asarray(ranges, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return np.isfinite(r) & (r > 0.0) & (r < range_max)


@dataclass(frozen=True)
class LaserReading:
    """A planar scan; ranges[i] is at angle_min + i * angle_increment (rad, left positive)."""

    stamp_ns: int
    angle_min: float
    angle_increment: float
    ranges: np.ndarray
    range_max: float


@dataclass(frozen=True)
class LaserConfig:
    front_deg: tuple[float, float] = ranged((-30.0, 30.0), ge=-180, le=180)
    left_deg: tuple[float, float] = ranged((30.0, 90.0), ge=-180, le=180)
    right_deg: tuple[float, float] = ranged((-90.0, -30.0), ge=-180, le=180)
    safety_m: float = ranged(0.40, gt=0)  # the paper's safety distance
    half_width_m: float = 0.20  # the paper's laser-centre-to-robot-edge distance (rule 3)
    body_rear_m: float = 0.55  # how far the robot's outline reaches behind the laser
    reaction_s: float = 0.5  # fire this many seconds of travel before the safety distance
    x_m: float = ranged(0.2)  # the laser's place ahead of the robot frame's origin
    target_radius_m: float = 0.5  # returns this close to the tracked target are the target
    turn_rate: float = ranged(1.0, gt=0)  # rad/s while a rule turns the robot

    def __post_init__(self) -> None:
        for name in ("front_deg", "left_deg", "right_deg"):
            lo, hi = getattr(self, name)
            if not lo < hi:  # [30, -30] held no angle: the front rule could never fire
                raise ValueError(f"{name} must go from low to high degrees, got [{lo}, {hi}]")


TURN_LEFT, STRAIGHT, TURN_RIGHT = 1, 0, -1


@dataclass(frozen=True)
class Avoidance:
    rule: int | None  # the rule in force, None when none is
    turn: int  # TURN_LEFT, STRAIGHT or TURN_RIGHT
    fired: bool  # the rule began at this scan


class SectorSplitter:
    """Sector index masks cached per scan geometry, so a scan costs a few numpy reductions."""

    def __init__(self, config: LaserConfig) -> None:
        self.config = config
        self._key: tuple[float, float, int] | None = None  # None: nothing prepared yet
        none = np.empty(0)
        self._masks: tuple[np.ndarray, np.ndarray, np.ndarray] = (none, none, none)
        self._cos, self._sin, self._abs_sin = none, none, none

    def _prepare(self, scan: LaserReading) -> None:
        key = (scan.angle_min, scan.angle_increment, len(scan.ranges))
        if key == self._key:
            return
        angles = scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
        deg = np.degrees(angles)
        eps = 1e-6

        def inside(lim: tuple[float, float]) -> np.ndarray:
            return (deg >= lim[0] - eps) & (deg <= lim[1] + eps)

        c = self.config
        self._masks = (inside(c.front_deg), inside(c.left_deg), inside(c.right_deg))
        self._cos, self._sin = np.cos(angles), np.sin(angles)
        self._abs_sin = np.abs(self._sin)
        self._key = key

    def nearest_on_ray(
        self,
        scan: LaserReading,
        origin: tuple[float, float],
        azimuth: float,
        width_m: float = 0.3,
    ) -> tuple[float, float] | None:
        """The nearest return (robot frame) within width_m of a ray from origin (robot frame)
        at azimuth: with one camera left, where along its ray the target stands."""
        self._prepare(scan)
        r = np.asarray(scan.ranges, dtype=np.float64)
        valid = echoes(r, scan.range_max)
        x = self.config.x_m + np.where(valid, r, 0.0) * self._cos - origin[0]
        y = np.where(valid, r, 0.0) * self._sin - origin[1]
        dx, dy = math.cos(azimuth), math.sin(azimuth)
        along, across = x * dx + y * dy, np.abs(x * dy - y * dx)
        hit = valid & (along > 0.0) & (across < width_m)
        if not hit.any():
            return None
        k = int(np.argmin(np.where(hit, along, np.inf)))
        return float(x[k] + origin[0]), float(y[k] + origin[1])

    def _from_body(self, r: np.ndarray) -> np.ndarray:
        """Distance of each return from the robot's outline: x in [-body_rear_m, 0] behind the
        laser, |y| <= half_width_m."""
        c = self.config
        x, y = r * self._cos, r * self._sin
        dx = np.maximum(np.maximum(x, -c.body_rear_m - x), 0.0)
        dy = np.maximum(np.abs(y) - c.half_width_m, 0.0)
        return np.hypot(dx, dy)

    def sectors(
        self, scan: LaserReading, target_xy: tuple[float, float] | None = None
    ) -> LaserSectors:
        """The sectors of a scan; target_xy (robot frame, m) masks out the target's returns."""
        self._prepare(scan)
        r = np.asarray(scan.ranges, dtype=np.float64)
        valid = echoes(r, scan.range_max)
        if target_xy is not None:
            tx, ty = target_xy[0] - self.config.x_m, target_xy[1]
            with np.errstate(invalid="ignore"):
                near = np.hypot(r * self._cos - tx, r * self._sin - ty)
            valid &= ~(near < self.config.target_radius_m)
        r = np.where(valid, r, np.inf)
        with np.errstate(invalid="ignore"):
            gap = np.where(valid, self._from_body(np.where(valid, r, 0.0)), np.inf)
        front, left, right = self._masks
        out = []
        for m in (front, left, right):
            sub = np.where(m, gap, np.inf)
            k = int(np.argmin(sub))
            out.append((float(sub[k]), k))
        (f, _), (lft, kl), (rgt, kr) = out
        lat_l = float(r[kl] * self._abs_sin[kl]) if math.isfinite(lft) else math.inf
        lat_r = float(r[kr] * self._abs_sin[kr]) if math.isfinite(rgt) else math.inf
        return LaserSectors(f, lft, rgt, lat_l, lat_r)


class Avoider:
    """The four rules with their "until" memory."""

    def __init__(self, config: LaserConfig) -> None:
        self.config = config
        self.rule: int | None = None
        self.turn = STRAIGHT

    def reset(self) -> None:
        self.rule, self.turn = None, STRAIGHT

    def _exited(self, s: LaserSectors, d: float) -> bool:
        if self.rule == 1:
            return s.right_m > d
        if self.rule == 2:
            return s.left_m > d
        if self.rule == 3 and self.turn == STRAIGHT:
            return not (s.left_m < d and s.right_m < d)  # through the gap
        return s.left_m > d and s.front_m > d  # 3 (turning right) and 4

    def trigger_m(self, speed: float) -> float:
        """The distance from the body at which a rule fires and ends, at this forward speed."""
        return self.config.safety_m + self.config.reaction_s * max(speed, 0.0)

    def step(self, s: LaserSectors, speed: float = 0.0) -> Avoidance:
        """The rule in force for these sectors, the robot driving forward at `speed` m/s."""
        d = self.trigger_m(speed)
        if self.rule is not None and not self._exited(s, d):
            return Avoidance(self.rule, self.turn, False)
        rule, turn = self._choose(s, d)
        fired = rule is not None and (rule, turn) != (self.rule, self.turn)
        self.rule, self.turn = rule, turn
        return Avoidance(rule, turn, fired)

    def _choose(self, s: LaserSectors, d: float) -> tuple[int | None, int]:
        c = self.config
        if s.front_m < d:
            return 4, TURN_RIGHT
        if s.left_m < d and s.right_m < d:
            if s.left_lateral_m > c.half_width_m and s.right_lateral_m > c.half_width_m:
                return 3, STRAIGHT
            return 3, TURN_RIGHT
        if s.right_m < d:
            return 1, TURN_LEFT
        if s.left_m < d:
            return 2, TURN_RIGHT
        return None, STRAIGHT
