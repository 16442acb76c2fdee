"""The ground plane (paper 1, section III): a pinhole camera of known height and pitch.

The robot frame is x forward, y left, z up, with the camera at (0, 0, mount_height_m) pitched
down by pitch_deg. The camera's optical frame is x right, y down, z along the optical axis.
Where the paper maps the ball's contact pixel to the ground, we intersect the ray through the
detected ball centre with the plane z = ball radius: the centre is what the ODM measures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.optimize import brentq
from tracklens.pipelines.ranges import ranged


@dataclass(frozen=True)
class PinholeCamera:
    width: int = ranged(gt=0, le=8192)
    height: int = ranged(gt=0, le=8192)
    fx: float = ranged(gt=0)
    fy: float = ranged(gt=0)
    cx: float = ranged()
    cy: float = ranged()
    mount_height_m: float = ranged(gt=0)
    pitch_deg: float = ranged(gt=-90, lt=90)

    @cached_property
    def rotation(self) -> np.ndarray:
        """Camera-to-robot rotation; its columns are the optical axes in the robot frame."""
        a = math.radians(self.pitch_deg)
        s, c = math.sin(a), math.cos(a)
        return np.array([[0.0, -s, c], [-1.0, 0.0, 0.0], [0.0, -c, -s]])

    @property
    def position(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.mount_height_m])

    def ray(self, u: float, v: float) -> np.ndarray:
        """Unnormalised direction, in the robot frame, of the ray through pixel (u, v)."""
        return self.rotation @ np.array([(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0])

    def pixel_to_ground(self, u: float, v: float, z: float = 0.0) -> np.ndarray | None:
        """Where the ray through (u, v) meets the plane at height z; None above the horizon."""
        d = self.ray(u, v)
        drop = z - self.mount_height_m
        if d[2] * drop <= 0.0:
            return None
        t = drop / d[2]
        return np.array([t * d[0], t * d[1]])

    def project(self, point: np.ndarray) -> np.ndarray | None:
        """Pixel (u, v) of a robot-frame 3D point; None behind the camera."""
        p = self.rotation.T @ (np.asarray(point, dtype=float) - self.position)
        if p[2] <= 1e-9:
            return None
        return np.array([self.fx * p[0] / p[2] + self.cx, self.fy * p[1] / p[2] + self.cy])

    def ground_to_pixel(self, x: float, y: float, z: float = 0.0) -> np.ndarray | None:
        return self.project(np.array([x, y, z]))

    def ball_axes_px(self, u: float, v: float, radius_m: float) -> tuple[float, float] | None:
        """Semi-axes (major, minor), px, of the image of a ball of radius_m resting on the ground
        and seen at pixel (u, v); None above the horizon.

        A sphere seen under the half-angle a = asin(R / d), its centre t off the optical axis,
        images as an ellipse with semi-axes f sin(a) cos(a) / (cos^2 t - sin^2 a) (radial) and
        f sin(a) / sqrt(cos^2 t - sin^2 a). On the axis both are f tan(a); off it the ellipse
        grows (about 1.3x at the top of a 90-degree image).
        """
        ground = self.pixel_to_ground(u, v, radius_m)
        if ground is None:
            return None
        rel = np.array([ground[0], ground[1], radius_m]) - self.position
        d = float(np.linalg.norm(rel))
        if d <= radius_m:
            return None
        return _sphere_axes(self.focal_px, radius_m / d, float(rel @ self.rotation[:, 2]) / d)

    @property
    def focal_px(self) -> float:
        """The focal length f, px (fx and fy averaged)."""
        return 0.5 * (self.fx + self.fy)

    def off_axis_cos(self, u: float, v: float) -> float:
        """cos t, t the angle between the ray through (u, v) and the optical axis."""
        d = self.ray(u, v)
        return float(d @ self.rotation[:, 2]) / float(np.linalg.norm(d))

    def point_on_ray(self, u: float, v: float, distance_m: float) -> np.ndarray:
        """The robot-frame 3D point at distance_m from the camera along the ray through (u, v)."""
        d = self.ray(u, v)
        return self.position + distance_m * d / float(np.linalg.norm(d))

    def range_from_radius(self, u: float, v: float, r_px: float, radius_m: float) -> float | None:
        """Distance d, camera to ball centre, of a ball of radius_m imaged with the equal-area
        radius r_px at (u, v): the inverse of `expected_radius_px`. On the axis d = R / sin(a)
        with tan(a) = r / f, about f R / r; off the axis the image grows (see `ball_axes_px`),
        and ignoring it would put a ball at the top of a 90-degree image 30 % too near.
        None where no ball of that size fits (r_px not positive, the ray behind the camera)."""
        cos_t = self.off_axis_cos(u, v)
        if not r_px > 0.0 or cos_t <= 0.0:
            return None
        f = self.focal_px

        def excess(sin_a: float) -> float:
            axes = _sphere_axes(f, sin_a, cos_t)
            return (math.inf if axes is None else math.sqrt(axes[0] * axes[1])) - r_px

        # The image's radius grows monotonically with sin(a) in (0, cos t), without bound.
        hi = cos_t * (1.0 - 1e-9)
        if excess(hi) <= 0.0:
            return None
        return radius_m / brentq(excess, 1e-12, hi, xtol=1e-12)

    def expected_radius_px(self, u: float, v: float, radius_m: float) -> float | None:
        """Equal-area radius of that ellipse: the ball's apparent radius at pixel (u, v)."""
        axes = self.ball_axes_px(u, v, radius_m)
        return None if axes is None else math.sqrt(axes[0] * axes[1])

    def measurement_covariance(
        self, u: float, v: float, z: float, sigma_px: float
    ) -> np.ndarray | None:
        """Ground covariance of a pixel measurement with isotropic noise sigma_px (first order).

        This is how measurement noise grows with distance: the Jacobian of pixel_to_ground.
        """
        h = 0.5
        found = [
            self.pixel_to_ground(u + du, v + dv, z) for du, dv in ((h, 0), (-h, 0), (0, h), (0, -h))
        ]
        pts = [p for p in found if p is not None]
        if len(pts) < len(found):
            return None
        J = np.column_stack([(pts[0] - pts[1]) / (2 * h), (pts[2] - pts[3]) / (2 * h)])
        return sigma_px**2 * (J @ J.T)

    def ground_range_m(self) -> float:
        """How far the ground can be seen along the image's centre column (inf past the horizon)."""
        ground = self.pixel_to_ground(self.cx, 0.0, 0.0)
        return math.inf if ground is None else float(ground[0])


def _sphere_axes(f: float, sin_a: float, cos_t: float) -> tuple[float, float] | None:
    """Semi-axes (radial, tangential), px, of a sphere seen under the half-angle a, its centre
    t off the optical axis (see `PinholeCamera.ball_axes_px`); None where it is not an ellipse."""
    den = cos_t * cos_t - sin_a * sin_a
    if cos_t <= 0.0 or den <= 0.0:
        return None
    return f * sin_a * math.sqrt(1.0 - sin_a * sin_a) / den, f * sin_a / math.sqrt(den)
