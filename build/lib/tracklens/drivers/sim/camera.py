"""The simulator's camera: a fixed pinhole on the robot, and its projections.

Frames: field (X along the length, Y left, Z up), robot (x forward, y left, z up, origin on the
ground under the robot's centre), optical (x right, y down, z along the axis). The camera sits at
(0, 0, mount_height_m) in the robot frame, pitched down by pitch_deg, with no roll and no
distortion. Pixel coordinates follow OpenCV: integer (u, v) is the centre of a pixel.

This is deliberately independent of ``pipelines`` (the pipeline must be tested against a
projection it does not share).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SimCamera:
    """The simulator's camera, handed to the app to build the pipeline's camera model."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    mount_height_m: float
    pitch_deg: float
    fps: float

    def camera_matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def rotation_opt_from_robot(self) -> np.ndarray:
        """Rows are the optical x, y, z axes written in the robot frame."""
        s, c = math.sin(math.radians(self.pitch_deg)), math.cos(math.radians(self.pitch_deg))
        return np.array([[0.0, -1.0, 0.0], [-s, 0.0, -c], [c, 0.0, -s]])


DEFAULT_CAMERA = SimCamera(
    width=640,
    height=480,
    fx=320.0,
    fy=320.0,
    cx=320.0,
    cy=240.0,
    mount_height_m=0.80,
    pitch_deg=40.0,
    fps=30.0,
)


def rot_z(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class CameraPose:
    """The camera placed in the field by a robot pose: field point -> optical frame -> pixel."""

    camera: SimCamera
    R: np.ndarray  # optical from field
    C: np.ndarray  # camera centre in the field frame

    @classmethod
    def from_robot(cls, camera: SimCamera, x: float, y: float, theta: float) -> CameraPose:
        R = camera.rotation_opt_from_robot() @ rot_z(theta).T
        return cls(camera, R, np.array([x, y, camera.mount_height_m]))

    def to_optical(self, pts: np.ndarray) -> np.ndarray:
        """(N, 3) field points -> (N, 3) optical-frame points."""
        return (np.asarray(pts, float) - self.C) @ self.R.T

    def project_optical(self, pc: np.ndarray) -> np.ndarray:
        """(N, 3) optical points with z > 0 -> (N, 2) pixels."""
        cam = self.camera
        z = pc[:, 2]
        return np.stack([cam.fx * pc[:, 0] / z + cam.cx, cam.fy * pc[:, 1] / z + cam.cy], axis=1)

    def rays(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unnormalised field-frame ray directions through pixels (u, v); shape (..., 3)."""
        cam = self.camera
        d_opt = np.stack(
            [(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u, dtype=float)], axis=-1
        )
        return d_opt @ self.R  # R is orthonormal: field = R^T opt, row-vector form

    def ground_homography(self) -> np.ndarray:
        """3x3 H with pixel ~ H @ (X, Y, 1) for field points on the ground plane Z = 0."""
        M = np.column_stack([self.R[:, 0], self.R[:, 1], -self.R @ self.C])
        return self.camera.camera_matrix() @ M
