"""Composes one camera image: field warp, shadows, boxes in depth order, the exact ball,
lighting and noise. About 3-6 ms a 640x480 frame on one core (see bench/bench_sim.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .ball import BallView, render_ball
from .boxes import (
    Box,
    BoxGeometry,
    clip_frustum,
    draw_polygon,
    polygon_bbox,
    visible_faces,
)
from .camera import CameraPose, SimCamera
from .field import MIP_LEVELS, TEXEL_M, FieldTexture, field_texture, static_boxes
from .lighting import LIGHT_DIR, apply_gains
from .noise import add_noise

BALL_SHADOW = ((0.085, 0.55), (0.16, 0.25))  # (radius m, darkening) inner, outer
ROBOT_SHADOW = ((0.12, 0.3), (0.0, 0.6))  # (footprint expansion m, darkening) outer, inner


def _mip_bands(cam: SimCamera) -> list[tuple[int, int, int]]:
    """(row0, row1, level) bands: the texture level whose texel best matches each row's ground
    footprint along the centre column (the camera has no roll, so rows are what matter)."""
    pose = CameraPose.from_robot(cam, 0.0, 0.0, 0.0)
    Hinv = np.linalg.inv(pose.ground_homography())

    def ground(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        p = np.stack([u, v, np.ones_like(u)], axis=1) @ Hinv.T
        return p[:, :2] / p[:, 2:3]

    v = np.arange(cam.height, dtype=float)
    u = np.full_like(v, cam.cx)
    g = ground(u, v)
    fv = np.linalg.norm(ground(u, v + 0.5) - ground(u, v - 0.5), axis=1)
    fu = np.linalg.norm(ground(u + 0.5, v) - ground(u - 0.5, v), axis=1)
    ok = np.isfinite(g).all(axis=1)
    fp = np.where(ok, np.sqrt(fv * fu), 1.0)
    levels = np.clip(np.floor(np.log2(np.maximum(fp, 1e-6) / TEXEL_M) + 0.3), 0, MIP_LEVELS - 1)
    bands = []
    start = 0
    for r in range(1, cam.height + 1):
        if r == cam.height or levels[r] != levels[start]:
            bands.append((start, r, int(levels[start])))
            start = r
    return bands


@dataclass
class Scene:
    """What is in the world at one instant (field frame)."""

    robot_pose: tuple[float, float, float]
    ball_xy: tuple[float, float]
    robots: list[Box]
    gains_bgr: np.ndarray
    ball_bgr: np.ndarray


class Renderer:
    def __init__(self, camera: SimCamera, ball_radius: float) -> None:
        self.camera = camera
        self.ball_radius = ball_radius
        self.texture: FieldTexture = field_texture()
        self.bands = _mip_bands(camera)
        self.static = static_boxes()
        self._static_geom = BoxGeometry.of(self.static)
        self._tex_maps = [self.texture.field_from_texel(k) for k in range(MIP_LEVELS)]
        self._border = tuple(float(c) for c in self.texture.floor_bgr)

    # -- pieces -------------------------------------------------------------------------
    def _ground(self, img: np.ndarray, pose: CameraPose) -> None:
        Hg = pose.ground_homography()
        for r0, r1, level in self.bands:
            T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -r0], [0.0, 0.0, 1.0]])
            M = T @ Hg @ self._tex_maps[level]
            cv2.warpPerspective(
                self.texture.levels[level],
                M,
                (self.camera.width, r1 - r0),
                dst=img[r0:r1],
                flags=cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_CONSTANT,
                borderValue=self._border,
            )

    def _ground_poly_px(self, pose: CameraPose, xy: np.ndarray) -> np.ndarray | None:
        pts = np.column_stack([xy, np.zeros(len(xy))])
        pc = clip_frustum(pose.to_optical(pts), pose)
        return pose.project_optical(pc) if len(pc) >= 3 else None

    def _shadow(self, img: np.ndarray, pose: CameraPose, rings: list[tuple[np.ndarray, float]]):
        """Darken the ground under an object: rings of (ground polygon, darkening), outer first."""
        polys = []
        for xy, dark in rings:
            p = self._ground_poly_px(pose, xy)
            if p is not None:
                polys.append((p, dark))
        if not polys:
            return
        W, H = self.camera.width, self.camera.height
        allp = np.concatenate([p for p, _ in polys])
        x0, y0 = max(int(allp[:, 0].min()) - 2, 0), max(int(allp[:, 1].min()) - 2, 0)
        x1, y1 = min(int(allp[:, 0].max()) + 3, W), min(int(allp[:, 1].max()) + 3, H)
        if x1 <= x0 or y1 <= y0:
            return
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        for p, dark in polys:
            draw_polygon(mask, p - (x0, y0), (round(255 * dark),))
        keep = cv2.GaussianBlur(255 - mask, (5, 5), 0)
        roi = img[y0:y1, x0:x1]
        cv2.multiply(roi, cv2.cvtColor(keep, cv2.COLOR_GRAY2BGR), dst=roi, scale=1.0 / 255.0)

    @staticmethod
    def _disc(cx: float, cy: float, r: float, n: int = 20) -> np.ndarray:
        a = np.linspace(0, 2 * math.pi, n, endpoint=False)
        return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])

    @staticmethod
    def _footprint(box: Box, margin: float) -> np.ndarray:
        c = box.corners()[[0, 1, 3, 2], :2]
        centre = np.array([box.cx, box.cy])
        d = c - centre
        scale = 1.0 + margin / (0.5 * min(box.sx, box.sy))
        return centre + d * scale

    # -- whole frame --------------------------------------------------------------------
    def render(
        self, scene: Scene, noise: tuple[np.ndarray, np.ndarray] | None
    ) -> tuple[np.ndarray, BallView]:
        cam = self.camera
        pose = CameraPose.from_robot(cam, *scene.robot_pose)
        img = np.empty((cam.height, cam.width, 3), np.uint8)
        self._ground(img, pose)

        bx, by = scene.ball_xy
        sx, sy = -LIGHT_DIR[0] / LIGHT_DIR[2] * self.ball_radius, -LIGHT_DIR[1] / LIGHT_DIR[2]
        sy *= self.ball_radius
        self._shadow(
            img,
            pose,
            [(self._disc(bx + sx, by + sy, r), d) for r, d in reversed(BALL_SHADOW)],
        )
        for box in scene.robots:
            rings = [(self._footprint(box, m), d) for m, d in ROBOT_SHADOW]
            self._shadow(img, pose, rings)

        geom = self._static_geom.concat(BoxGeometry.of(scene.robots))
        drawn = []
        for b, faces in visible_faces(geom, pose, LIGHT_DIR):
            box = geom.boxes[b]
            drawn.append((math.hypot(box.cx - pose.C[0], box.cy - pose.C[1]), box, faces))
        drawn.sort(key=lambda e: -e[0])
        occluders = []
        for _, box, faces in drawn:
            for poly, shade in faces:
                draw_polygon(img, poly, tuple(c * shade for c in box.bgr))
            occluders.append((box, polygon_bbox([p for p, _ in faces])))

        centre = np.array([bx, by, self.ball_radius])
        view = render_ball(pose, centre, self.ball_radius, scene.ball_bgr, LIGHT_DIR, occluders)
        if view.patch is not None:
            p = view.patch
            h, w = p.alpha.shape
            roi = img[p.y0 : p.y0 + h, p.x0 : p.x0 + w]
            out = roi * (1.0 - p.alpha[..., None]) + p.premult
            roi[:] = np.clip(out + 0.5, 0, 255).astype(np.uint8)

        apply_gains(img, scene.gains_bgr)
        if noise is not None:
            add_noise(img, noise)
        return img, view

    def ball_view(self, scene: Scene) -> BallView:
        """The ball's exact image geometry only (no image): for ground truth without rendering."""
        pose = CameraPose.from_robot(self.camera, *scene.robot_pose)
        geom = self._static_geom.concat(BoxGeometry.of(scene.robots))
        occluders = [
            (geom.boxes[b], polygon_bbox([p for p, _ in faces]))
            for b, faces in visible_faces(geom, pose, LIGHT_DIR)
        ]
        centre = np.array([*scene.ball_xy, self.ball_radius])
        return render_ball(
            pose, centre, self.ball_radius, scene.ball_bgr, LIGHT_DIR, occluders, shade=False
        )
