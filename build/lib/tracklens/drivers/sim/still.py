"""Single still frames for detector tests: a robot on the field, the ball at a chosen place."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .camera import DEFAULT_CAMERA
from .lighting import LightDrift
from .noise import noise_frames
from .render import Renderer, Scene
from .simulator import BALL_RADIUS_M, START_NS, ball_bgr, robot_box
from .truth import BallTruth, make_truth

# The robot stands in its own half looking up the field: the centre circle, halfway line,
# a touch line and the far penalty area are in view.
STILL_ROBOT_POSE = (-5.0, -1.0, 0.12)


@dataclass(frozen=True)
class StillFrame:
    image: np.ndarray  # BGR uint8 480x640x3
    truth: BallTruth
    ball_mask: np.ndarray  # bool HxW, the ball's visible pixels (coverage >= 0.5, before noise)


_renderer: Renderer | None = None


def _get_renderer() -> Renderer:
    global _renderer
    if _renderer is None:
        _renderer = Renderer(DEFAULT_CAMERA, BALL_RADIUS_M)
    return _renderer


def _clutter(distance_m: float, bearing: float) -> list[tuple[float, float, float]]:
    """Robot-frame poses of black robots that stand near the ball but never in front of it."""
    out = []
    for rel_d, rel_b, yaw in ((1.6, 0.45, 0.4), (2.8, -0.35, -0.2), (4.5, 0.12, 1.0)):
        d = distance_m + rel_d
        b = bearing + rel_b * (1.0 if bearing <= 0.3 else -1.0)
        out.append((d * math.cos(b), d * math.sin(b), yaw))
    return out


def still_scene(
    distance_m: float,
    bearing_deg: float = 0.0,
    *,
    ball_hue: int,
    ball_saturation: int = 230,
    light: float = 1.0,
    clutter: bool = True,
) -> Scene:
    """The scene of `render_still`: the robot at STILL_ROBOT_POSE, the ball at that ground
    distance and bearing from it, black robots near the ball when `clutter`."""
    x, y, th = STILL_ROBOT_POSE
    b = math.radians(bearing_deg)
    c, s = math.cos(th), math.sin(th)

    def to_field(rx: float, ry: float) -> tuple[float, float]:
        return x + c * rx - s * ry, y + s * rx + c * ry

    ball_xy = to_field(distance_m * math.cos(b), distance_m * math.sin(b))
    robots = []
    if clutter:
        for rx, ry, yaw in _clutter(distance_m, b):
            robots.append(robot_box((*to_field(rx, ry), th + yaw)))
    return Scene(
        STILL_ROBOT_POSE,
        ball_xy,
        robots,
        LightDrift.constant(light).gains_bgr(0.0),
        ball_bgr(ball_hue, ball_saturation),
    )


def render_still(
    distance_m: float,
    bearing_deg: float = 0.0,
    *,
    ball_hue: int,
    ball_saturation: int = 230,
    light: float = 1.0,
    seed: int = 0,
    clutter: bool = True,
) -> StillFrame:
    """A robot standing on the field with the ball at that ground distance (robot centre to
    ball centre) and bearing (degrees, left positive), for detector tests. No lighting drift;
    ``light`` scales the illumination; ``seed`` picks the sensor noise."""
    r = _get_renderer()
    scene = still_scene(
        distance_m,
        bearing_deg,
        ball_hue=ball_hue,
        ball_saturation=ball_saturation,
        light=light,
        clutter=clutter,
    )
    cam = r.camera
    noise = noise_frames(np.random.default_rng(seed), (cam.height, cam.width), 1)[0]
    image, view = r.render(scene, noise)
    mask = np.zeros((cam.height, cam.width), bool)
    if view.patch is not None:
        p = view.patch
        h, w = p.alpha.shape
        mask[p.y0 : p.y0 + h, p.x0 : p.x0 + w] = p.alpha >= 0.5
    truth = make_truth(START_NS, 0, STILL_ROBOT_POSE, scene.ball_xy, (0.0, 0.0), view)
    return StillFrame(image, truth, mask)
