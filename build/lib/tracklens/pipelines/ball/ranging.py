"""The range to the ball along the ray through its centre: from the ground plane, from the ball's
apparent radius, or both fused (beyond paper 1, which has the ground plane only).

Symbols: f the focal length (px), R the ball's radius (m), r its apparent radius (px), d the
distance from the camera to the ball's centre (m), sigma_r and sigma_d their uncertainties.

- Ground: the ray through the centre meets the plane z = R at distance d_g (paper 1, section
  III); pixel noise sigma_px gives sigma_g by the ray's Jacobian. A ray at or above the horizon,
  or a ball held in the air, has no (true) ground point.
- Radius: d_r = f R / r, sigma_d = d sigma_r / r (first order). Off the optical axis a sphere
  images larger, so d_r inverts the camera model's own size law (`PinholeCamera.range_from_radius`).
- Both: when they agree within `CONSISTENT_SIGMAS` of their combined sigma, the inverse-variance
  fusion `fuse_ranges`. When they disagree and the radius says nearer, the ball is above the plane
  (lifted): the radius range alone. When the radius says farther, the blob is smaller than a
  ball there (partly hidden, cut by noise): the ground range alone, as the paper.

Every range places the ball on the same ray, so the position is the point at distance d on it;
its covariance is sigma_d along the ray and the pixel noise across it. The tracker's state stays
[px, py, vx, vy] (robot frame); the point's height is reported beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.compat import StrEnum

CONSISTENT_SIGMAS = 3.0  # two ranges within this many combined sigmas are of one ball


class RangeSource(StrEnum):
    GROUND = "ground"  # the ray through the centre meets the plane z = R (the paper)
    RADIUS = "radius"  # the apparent radius, d = f R / r
    FUSED = "fused"  # both, inverse-variance weighted


@dataclass(frozen=True)
class Range:
    """A distance d (m) from the camera to the ball's centre along its ray, and its variance."""

    d: float
    var: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.d) and self.d > 0.0):
            raise ValueError(f"a range must be positive and finite, got d = {self.d}")
        if not (math.isfinite(self.var) and self.var > 0.0):
            raise ValueError(f"a range's variance must be positive and finite, got {self.var}")


@dataclass(frozen=True)
class BallPosition:
    """A measurement for the tracker: the ball centre in the robot frame, and its range source."""

    xy: np.ndarray  # (x, y), m
    cov: np.ndarray  # its 2x2 covariance, m^2
    height_m: float  # z of the ball's centre, m (R on the ground)
    source: RangeSource
    ground: Range | None  # the two ranges it was made from (None: not available)
    radius: Range | None


def locate_ball(
    camera: PinholeCamera,
    u: float,
    v: float,
    radius_m: float,
    sigma_px: float,
    floor_m: float,
    radius: tuple[float, float] | None,
) -> BallPosition | None:
    """The ball centre seen at (u, v) with the pixel noise sigma_px, from the ground plane and
    from radius = (r, sigma_r) px when given; floor_m is added to the sigmas of the ground
    range and of the position (the ball not exactly where the plane says). None: no range."""
    ground = ground_range(camera, u, v, radius_m, sigma_px, floor_m)
    by_size = None if radius is None else radius_range(camera, u, v, *radius, radius_m)
    chosen = choose_range(ground, by_size)
    if chosen is None:
        return None
    rng, source = chosen
    if source is RangeSource.GROUND:
        # The paper's ground point, and its covariance through the plane's own Jacobian.
        xy = camera.pixel_to_ground(u, v, radius_m)
        cov = camera.measurement_covariance(u, v, radius_m, sigma_px)
        assert xy is not None and cov is not None  # ground_range found the same point
        height = radius_m
    else:
        xy, cov, height = position_on_ray(camera, u, v, rng, sigma_px)
    return BallPosition(xy, cov + np.eye(2) * floor_m**2, height, source, ground, by_size)


def ground_range(
    camera: PinholeCamera, u: float, v: float, radius_m: float, sigma_px: float, floor_m: float
) -> Range | None:
    """d_g, camera to where the ray through (u, v) meets z = R; sigma_g^2 from sigma_px by the
    derivative of d_g in u and v, plus floor_m^2. None above the horizon."""
    h = 0.5
    d = _ground_distance(camera, u, v, radius_m)
    near = [
        _ground_distance(camera, u + du, v + dv, radius_m)
        for du, dv in ((h, 0), (-h, 0), (0, h), (0, -h))
    ]
    if d is None:
        return None
    e, w, s, n = near
    if e is None or w is None or s is None or n is None:
        return None
    grad = ((e - w) / (2 * h), (s - n) / (2 * h))
    return Range(d, sigma_px**2 * (grad[0] ** 2 + grad[1] ** 2) + max(floor_m**2, 1e-12))


def radius_range(
    camera: PinholeCamera, u: float, v: float, r_px: float, sigma_r_px: float, radius_m: float
) -> Range | None:
    """d_r = f R / r (off-axis corrected), sigma_d = d sigma_r / r. None where no ball fits."""
    d = camera.range_from_radius(u, v, r_px, radius_m)
    if d is None:
        return None
    return Range(d, (d * sigma_r_px / r_px) ** 2)


def fuse_ranges(ground: Range, radius: Range) -> Range:
    """Inverse-variance fusion of two ranges of one ball along one ray:
    d = (d_g / sigma_g^2 + d_r / sigma_r^2) / (1 / sigma_g^2 + 1 / sigma_r^2),
    sigma^2 = 1 / (1 / sigma_g^2 + 1 / sigma_r^2)."""
    # Beyond paper 1 (ground plane only): the radius also ranges a ball off the plane.
    w_g, w_r = 1.0 / ground.var, 1.0 / radius.var
    return Range((w_g * ground.d + w_r * radius.d) / (w_g + w_r), 1.0 / (w_g + w_r))


def consistent(a: Range, b: Range) -> bool:
    """Whether two ranges agree within CONSISTENT_SIGMAS of their combined sigma."""
    return abs(a.d - b.d) <= CONSISTENT_SIGMAS * math.sqrt(a.var + b.var)


def choose_range(ground: Range | None, radius: Range | None) -> tuple[Range, RangeSource] | None:
    """The range a measurement uses, and which it is (the module's docstring has the rule)."""
    if ground is not None and radius is not None:
        if consistent(ground, radius):
            return fuse_ranges(ground, radius), RangeSource.FUSED
        if radius.d < ground.d:
            return radius, RangeSource.RADIUS
        return ground, RangeSource.GROUND
    if radius is not None:
        return radius, RangeSource.RADIUS
    if ground is not None:
        return ground, RangeSource.GROUND
    return None


def position_on_ray(
    camera: PinholeCamera, u: float, v: float, rng: Range, sigma_px: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """The ball at rng.d along the ray through (u, v): its (x, y), their covariance (sigma_d
    along the ray, sigma_px across it, first order) and its height z."""
    p = camera.point_on_ray(u, v, rng.d)
    h = 0.5
    du = (camera.point_on_ray(u + h, v, rng.d) - camera.point_on_ray(u - h, v, rng.d)) / (2 * h)
    dv = (camera.point_on_ray(u, v + h, rng.d) - camera.point_on_ray(u, v - h, rng.d)) / (2 * h)
    e = (p - camera.position) / rng.d
    J = np.column_stack([du[:2], dv[:2]])
    cov = rng.var * np.outer(e[:2], e[:2]) + sigma_px**2 * (J @ J.T)
    return p[:2].copy(), cov, float(p[2])


def _ground_distance(camera: PinholeCamera, u: float, v: float, radius_m: float) -> float | None:
    g = camera.pixel_to_ground(u, v, radius_m)
    if g is None:
        return None
    return float(np.linalg.norm(np.array([g[0], g[1], radius_m]) - camera.position))
