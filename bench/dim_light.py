"""The centre and range of a shaded ball: the ODM's centre choices on rendered stills.

Run: `.venv/bin/python -m bench.dim_light [--lights 1.0,0.5,0.35]`.
Each still (simulator, `render_still`) has the ball at one of 8 distances (0.6 to 8 m) and 2
bearings, in each of the Table I hues, under one light level (0.5: dim, the shaded underside
below the ODM's V bound). ACD picks the hue interval; each ODM variant then measures the ball.
Per light and variant: the centre's error against the true projected centre (px), the range of
the pipeline's measurement (`pipelines.ball.ranging.locate_ball`: ground, radius or fused)
against the true distance, and the ground-only and radius-only ranges. The issue's target in dim
light: the centre within 2 px, the range within 5 %.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import BallSimulator, render_still
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball
from tracklens.pipelines.ball.ranging import locate_ball, radius_range

from bench.table1_range import COLOURS

DISTANCES = (0.6, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
BEARINGS = (0.0, 15.0)
VARIANTS = {
    "literal (paper)": OdmConfig(mode="literal"),
    "moments, lit part (before)": OdmConfig(centre="moments", dark_v_min=255),
    "enclosing, lit part": OdmConfig(centre="enclosing", dark_v_min=255),
    "fit, lit part": OdmConfig(centre="fit", dark_v_min=255),
    "moments, lit + dark": OdmConfig(centre="moments"),
    "enclosing, lit + dark": OdmConfig(centre="enclosing"),
    "fit, lit + dark (default)": OdmConfig(),
}


@dataclass
class Errors:
    centre_px: list[float]
    located: list[float]  # relative range errors
    ground: list[float]
    radius: list[float]
    missed: int = 0


def _pct(values: list[float], q: float) -> str:
    return "-" if not values else f"{100 * float(np.percentile(values, q)):.1f}"


def _px(values: list[float], q: float) -> str:
    return "-" if not values else f"{float(np.percentile(values, q)):.1f}"


def measure(light: float, seed: int) -> dict[str, Errors]:
    sim = BallSimulator()
    camera = pinhole_from_sim(sim.camera)
    cfg = BallPipelineConfig()
    radius_m = sim.ball_radius_m
    out = {name: Errors([], [], [], []) for name in VARIANTS}
    for hue in COLOURS.values():
        for distance in DISTANCES:
            for bearing in BEARINGS:
                still = render_still(distance, bearing, ball_hue=hue, light=light, seed=seed)
                truth = still.truth
                true_range = math.hypot(truth.x_m, truth.y_m)
                interval = detect_colour(still.image, AcdConfig(), camera, radius_m).interval
                for name, odm in VARIANTS.items():
                    errors = out[name]
                    det = (
                        None
                        if interval is None
                        else detect_ball(still.image, interval, odm).detection
                    )
                    if det is None:
                        errors.missed += 1
                        continue
                    errors.centre_px.append(math.hypot(det.u - truth.u, det.v - truth.v))
                    sigma_px = cfg.tracker.pixel_sigma
                    floor = cfg.tracker.measurement_floor_m
                    size = (det.radius_px, det.radius_sigma_px)
                    located = locate_ball(camera, det.u, det.v, radius_m, sigma_px, floor, size)
                    if located is not None:
                        rel = float(np.hypot(*located.xy)) / true_range - 1.0
                        errors.located.append(abs(rel))
                    ground = camera.pixel_to_ground(det.u, det.v, radius_m)
                    if ground is not None:
                        errors.ground.append(abs(float(np.hypot(*ground)) / true_range - 1.0))
                    by_size = radius_range(camera, det.u, det.v, *size, radius_m)
                    if by_size is not None:
                        p = camera.point_on_ray(det.u, det.v, by_size.d)
                        errors.radius.append(abs(float(np.hypot(p[0], p[1])) / true_range - 1.0))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lights", default="1.0,0.5,0.35", help="light levels, comma separated")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    print(
        "| light | ODM centre | balls | centre err median / p95 / max (px) "
        "| range err median / p95 / max (%) | ground only max (%) | radius only median / max (%) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for light in (float(x) for x in args.lights.split(",")):
        for name, e in measure(light, args.seed).items():
            found = len(e.centre_px)
            print(
                f"| {light} | {name} | {found}/{found + e.missed} "
                f"| {_px(e.centre_px, 50)} / {_px(e.centre_px, 95)} / {_px(e.centre_px, 100)} "
                f"| {_pct(e.located, 50)} / {_pct(e.located, 95)} / {_pct(e.located, 100)} "
                f"| {_pct(e.ground, 100)} | {_pct(e.radius, 50)} / {_pct(e.radius, 100)} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
