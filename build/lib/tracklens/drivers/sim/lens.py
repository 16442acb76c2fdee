"""A distorting lens for the simulator's camera (fisheye or radial-tangential), so the pipeline's
camera model can be tested on images a real lens would give.

The scene is rendered through a wider pinhole of the same focal length (``margin`` times the
size, same optical centre), then each output pixel takes what its undistorted ray sees
(cv2.remap). Written against OpenCV's own distortion functions, not against ``pipelines``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cv2
import numpy as np

from .camera import SimCamera
from .render import Renderer, Scene


@dataclass(frozen=True)
class Lens:
    """``model`` "equidistant" (D = k1..k4) or "plumb_bob" (D = k1 k2 p1 p2 k3)."""

    model: str
    d: tuple[float, ...]

    def __post_init__(self) -> None:
        sizes = {"equidistant": 4, "plumb_bob": 5}
        if self.model not in sizes or len(self.d) != sizes[self.model]:
            raise ValueError(
                f"lens {self.model!r} with {len(self.d)} coefficients: want one of"
                " equidistant (4) or plumb_bob (5)"
            )

    def undistort_px(self, camera: SimCamera, pts: np.ndarray) -> np.ndarray:
        """Normalised (x, y) of the rays through distorted pixels ``pts`` (N, 2)."""
        K = camera.camera_matrix()
        src = pts.reshape(-1, 1, 2).astype(np.float64)
        D = np.array(self.d, dtype=np.float64)
        if self.model == "equidistant":
            out = cv2.fisheye.undistortPoints(src, K, D)
        else:
            out = cv2.undistortPoints(src, K, D)
        return out.reshape(-1, 2)


class DistortedRenderer:
    """Renders ``camera``'s view through ``lens``: a Renderer of a wider pinhole, remapped."""

    def __init__(self, camera: SimCamera, ball_radius: float, lens: Lens, margin: float = 2.5):
        self.camera = camera
        self.lens = lens
        W, H = round(camera.width * margin), round(camera.height * margin)
        wide = dataclasses.replace(
            camera,
            width=W,
            height=H,
            cx=camera.cx + (W - camera.width) / 2,
            cy=camera.cy + (H - camera.height) / 2,
        )
        self.inner = Renderer(wide, ball_radius)
        u, v = np.meshgrid(np.arange(camera.width), np.arange(camera.height))
        xy = lens.undistort_px(camera, np.column_stack([u.ravel(), v.ravel()]).astype(float))
        shape = (camera.height, camera.width)
        self.map_x = (wide.fx * xy[:, 0] + wide.cx).reshape(shape).astype(np.float32)
        self.map_y = (wide.fy * xy[:, 1] + wide.cy).reshape(shape).astype(np.float32)

    def remap(self, wide_image: np.ndarray, *, nearest: bool = False) -> np.ndarray:
        flags = cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR
        return cv2.remap(wide_image, self.map_x, self.map_y, flags, borderMode=cv2.BORDER_REPLICATE)

    def render(self, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
        """(image BGR, the ball's visible pixels as a bool mask), both through the lens."""
        wide, view = self.inner.render(scene, None)
        mask = np.zeros(wide.shape[:2], np.uint8)
        if view.patch is not None:
            p = view.patch
            h, w = p.alpha.shape
            mask[p.y0 : p.y0 + h, p.x0 : p.x0 + w] = p.alpha >= 0.5
        return self.remap(wide), self.remap(mask, nearest=True).astype(bool)
