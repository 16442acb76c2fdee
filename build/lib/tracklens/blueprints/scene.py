"""The 3-D views' shared pieces: the robot frame, cameras as pinholes, covariance ellipsoids.

The robot frame is x forward, y left, z up (rerun's FLU), logged as the view coordinates of each
pipeline's root so its Spatial3DView opens with z up. A camera's optical frame is x right, y
down, z forward (RDF, what `rr.Pinhole` assumes): a camera entity carries an `rr.Transform3D`
whose `mat3x3` columns are the optical axes in its parent's frame and whose translation is the
optical centre, and an `rr.Pinhole` (static) under which its image and overlays are projected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from tracklens.blueprints.common import ellipse_axes

# A ground-plane covariance has no height: its ellipsoid is this thick (m), a disc in the view.
COVARIANCE_THICKNESS_M = 0.02
IMAGE_PLANE_DISTANCE_M = 0.4  # where a camera's image is drawn in front of it


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole's image size (px) and K (px)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float


def pan_tilt_rotation(pan: float, tilt: float) -> np.ndarray:
    """Camera-to-robot rotation of a pan/tilt head (pan left +, tilt up +, 0 0 looks along +x):
    its columns are the optical x (right), y (down), z (forward) in the robot frame."""
    cp, sp, ct, st = math.cos(pan), math.sin(pan), math.cos(tilt), math.sin(tilt)
    forward = np.array([ct * cp, ct * sp, st])
    left = np.array([-sp, cp, 0.0])
    up = np.array([-st * cp, -st * sp, ct])
    return np.column_stack([-left, -up, forward])


def on_plane(points: np.ndarray, z: float = 0.0) -> np.ndarray:
    """(N, 2) robot-frame points as (N, 3) at height z, float32 for rerun."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 2)
    return np.column_stack([p, np.full(len(p), z, np.float32)])


def covariance_ellipsoid(
    centre: tuple[float, float], cov: np.ndarray, n_sigma: float, **fields: object
) -> rr.Ellipsoids3D:
    """The n-sigma ellipse of a ground-plane covariance as a thin ellipsoid at the plane z = 0,
    its major axis turned about z (the 2-D polygon's eigen-decomposition)."""
    axes, vecs = ellipse_axes(cov, n_sigma)
    angle = math.atan2(float(vecs[1, 0]), float(vecs[0, 0]))
    return rr.Ellipsoids3D(
        centers=[(centre[0], centre[1], 0.0)],
        half_sizes=[(float(axes[0]), float(axes[1]), 0.5 * COVARIANCE_THICKNESS_M)],
        rotation_axis_angles=[rr.RotationAxisAngle(axis=(0.0, 0.0, 1.0), radians=angle)],
        **fields,  # type: ignore[arg-type]
    )


def camera_transform(rotation: np.ndarray, position: np.ndarray) -> rr.Transform3D:
    """A camera entity's pose in its parent's frame (optical frame to parent)."""
    return rr.Transform3D(
        translation=np.asarray(position, np.float32),
        mat3x3=np.asarray(rotation, np.float32),
    )


def pinhole(k: Intrinsics, rgb: tuple[int, int, int] | None = None) -> rr.Pinhole:
    """The camera's projection (RDF optical frame), its frustum drawn to the image plane (in
    `rgb`, or the viewer's colour)."""
    return rr.Pinhole(
        focal_length=[k.fx, k.fy],
        principal_point=[k.cx, k.cy],
        width=k.width,
        height=k.height,
        camera_xyz=rr.ViewCoordinates.RDF,
        image_plane_distance=IMAGE_PLANE_DISTANCE_M,
        color=rgb,
    )


def robot_box(
    half_length_m: float, half_width_m: float, height_m: float, rgb: tuple[int, int, int]
) -> rr.Boxes3D:
    """The robot's body: a wireframe box on the ground, centred under the robot frame's origin."""
    return rr.Boxes3D(
        centers=[(0.0, 0.0, 0.5 * height_m)],
        half_sizes=[(half_length_m, half_width_m, 0.5 * height_m)],
        colors=rgb,
        labels="robot",
        show_labels=False,
    )


def scene_view(origin: str, contents: list[str], name: str) -> rrb.Spatial3DView:
    """A pipeline's 3-D view over the robot frame, seen from behind and above the robot."""
    return rrb.Spatial3DView(
        origin=origin,
        contents=contents,
        name=name,
        background=(20, 20, 20),
        eye_controls=rrb.EyeControls3D(
            position=(-1.8, 1.6, 1.8), look_target=(2.5, 0.0, 0.2), eye_up=(0.0, 0.0, 1.0)
        ),
    )
