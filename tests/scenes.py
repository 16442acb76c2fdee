"""Still frames the simulator's field does not give: a ball anywhere in space (held in the air,
in front of a level camera) rendered by the simulator's own ray tracer on a plain wall; and the
ball pipeline's config for them (WALL_CONFIG)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from tracklens.drivers.sim import DEFAULT_CAMERA, SimCamera
from tracklens.drivers.sim.ball import BallView, render_ball
from tracklens.drivers.sim.camera import CameraPose
from tracklens.drivers.sim.lighting import LIGHT_DIR
from tracklens.drivers.sim.simulator import ball_bgr
from tracklens.pipelines.ball.acd import AcdConfig
from tracklens.pipelines.ball.config import BallPipelineConfig

LEVEL_CAMERA = replace(DEFAULT_CAMERA, mount_height_m=1.2, pitch_deg=0.0)  # hand-held, level
WALL_BGR = (215, 215, 215)  # a white wall: no saturation, nothing of the ball's hue
# In front of a wall there is no ground to learn a colour from, and the ground plane's size
# prior of the default ACD would rate a lifted ball too big: it is off here.
WALL_CONFIG = BallPipelineConfig(
    background=("white",), acd=AcdConfig(mode="rules", background=("white",), radius_floor=1.0)
)


def ball_on_wall(
    camera: SimCamera,
    centre_m: tuple[float, float, float],
    radius_m: float,
    *,
    hue: int = 60,
    light: float = 1.0,
    seed: int = 0,
) -> tuple[np.ndarray, BallView]:
    """A BGR frame of a ball whose centre is at centre_m (robot frame: x forward, y left, z up)
    in front of a plain wall, seen by `camera` on a robot at the origin; and its exact image."""
    pose = CameraPose.from_robot(camera, 0.0, 0.0, 0.0)
    colour = ball_bgr(hue, 230).astype(np.float64) * light
    # A level camera has rays with no vertical component: the ray tracer's misses then multiply
    # inf by 0 in a branch np.where discards.
    with np.errstate(invalid="ignore"):
        view = render_ball(pose, np.array(centre_m, float), radius_m, colour, LIGHT_DIR, [])
    image = np.empty((camera.height, camera.width, 3), np.float64)
    image[:] = WALL_BGR
    if view.patch is not None:
        p = view.patch
        h, w = p.alpha.shape
        roi = image[p.y0 : p.y0 + h, p.x0 : p.x0 + w]
        roi[:] = roi * (1.0 - p.alpha[..., None]) + p.premult
    noise = np.random.default_rng(seed).normal(0.0, 2.0, image.shape)
    return np.clip(image + noise + 0.5, 0, 255).astype(np.uint8), view
