"""A pan/tilt camera placed in the world: its pose from the robot pose and the pan/tilt angles.

Pan turns about the vertical axis (left positive), tilt about the camera's horizontal axis (up
positive), both about the optical centre at the mount point. The result is the ball simulator's
``CameraPose`` (optical from world rotation and centre), so its projection and clipping code
apply unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from ..camera import CameraPose, SimCamera
from .specs import PanTiltCameraSpec


def sim_camera(spec: PanTiltCameraSpec) -> SimCamera:
    """The intrinsics as the ball simulator's camera type (mount and pitch unused here)."""
    return SimCamera(
        width=spec.width,
        height=spec.height,
        fx=spec.fx,
        fy=spec.fy,
        cx=spec.cx,
        cy=spec.cy,
        mount_height_m=spec.z_m,
        pitch_deg=0.0,
        fps=spec.fps,
    )


def optical_from_robot(pan: float, tilt: float) -> np.ndarray:
    """Rows: the optical x (right), y (down) and z (forward) axes in the robot frame."""
    cp, sp, ct, st = math.cos(pan), math.sin(pan), math.cos(tilt), math.sin(tilt)
    forward = np.array([ct * cp, ct * sp, st])
    left = np.array([-sp, cp, 0.0])
    up = np.array([-st * cp, -st * sp, ct])
    return np.stack([-left, -up, forward])


def camera_pose(
    spec: PanTiltCameraSpec,
    cam: SimCamera,
    robot: tuple[float, float, float],
    pan: float,
    tilt: float,
) -> CameraPose:
    x, y, th = robot
    c, s = math.cos(th), math.sin(th)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    R = optical_from_robot(pan, tilt) @ Rz.T
    C = np.array([x + c * spec.x_m - s * spec.y_m, y + s * spec.x_m + c * spec.y_m, spec.z_m])
    return CameraPose(cam, R, C)
