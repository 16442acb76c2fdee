"""Ranging the ball off the ground plane: the radius range, the inverse-variance fusion, and the
pipeline on a level camera facing a wall and on a ball held in the air."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import DEFAULT_CAMERA, render_still
from tracklens.pipelines.ball.acd import AcdConfig, detect_colour
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.ranging import (
    Range,
    RangeSource,
    choose_range,
    fuse_ranges,
    ground_range,
    locate_ball,
    position_on_ray,
    radius_range,
)
from tracklens.pipelines.ball.result import TrackState

from tests.scenes import LEVEL_CAMERA, WALL_CONFIG, ball_on_wall

R = 0.11
PITCHED = pinhole_from_sim(DEFAULT_CAMERA)
LEVEL = pinhole_from_sim(LEVEL_CAMERA)
FRAME_NS = 33_333_333


@pytest.mark.parametrize("camera", [PITCHED, LEVEL], ids=["pitched", "level"])
@pytest.mark.parametrize("uv", [(320.0, 300.0), (40.0, 300.0), (600.0, 460.0), (320.0, 250.0)])
def test_range_from_radius_inverts_the_expected_radius(camera, uv) -> None:
    """A ball's apparent radius at any pixel, off the axis too, gives back its distance."""
    for d in (0.5, 1.3, 4.0, 9.0):
        ray = camera.ray(*uv)
        centre = camera.position + d * ray / np.linalg.norm(ray)
        uv_px = camera.project(centre)
        rel = centre - camera.position
        sin_a = R / float(np.linalg.norm(rel))
        cos_t = float(rel @ camera.rotation[:, 2]) / float(np.linalg.norm(rel))
        den = cos_t**2 - sin_a**2
        f = camera.focal_px
        r_px = math.sqrt(f * sin_a * math.sqrt(1 - sin_a**2) / den * f * sin_a / math.sqrt(den))
        assert camera.range_from_radius(*uv_px, r_px, R) == pytest.approx(d, rel=1e-6)
    # and it is more than f R / r off the axis (the image of a sphere grows there)
    on_axis = camera.focal_px * R / 20.0
    assert camera.range_from_radius(600.0, 460.0, 20.0, R) > on_axis


def test_range_from_radius_refuses_what_no_ball_gives() -> None:
    assert LEVEL.range_from_radius(320.0, 240.0, 0.0, R) is None
    assert LEVEL.range_from_radius(320.0, 240.0, -3.0, R) is None


def test_fusion_is_inverse_variance() -> None:
    g, r = Range(2.0, 0.01), Range(2.3, 0.04)
    fused = fuse_ranges(g, r)
    assert fused.d == pytest.approx((2.0 / 0.01 + 2.3 / 0.04) / (1 / 0.01 + 1 / 0.04))
    assert fused.var == pytest.approx(1.0 / (1 / 0.01 + 1 / 0.04))
    assert fused.var < min(g.var, r.var)
    assert 2.0 < fused.d < 2.3 and abs(fused.d - 2.0) < abs(fused.d - 2.3)  # nearer the surer
    assert fuse_ranges(Range(1.0, 0.02), Range(3.0, 0.02)).d == pytest.approx(2.0)


def test_which_range_is_used() -> None:
    ground = Range(3.0, 0.01)
    assert choose_range(ground, Range(3.1, 0.01))[1] is RangeSource.FUSED
    # the radius says much nearer: the ball is above the plane, off the ray's ground point
    assert choose_range(ground, Range(1.5, 0.01)) == (Range(1.5, 0.01), RangeSource.RADIUS)
    # the radius says much farther: a blob smaller than a ball there; the ground stands
    assert choose_range(ground, Range(6.0, 0.01)) == (ground, RangeSource.GROUND)
    assert choose_range(None, Range(2.0, 0.01))[1] is RangeSource.RADIUS
    assert choose_range(ground, None)[1] is RangeSource.GROUND
    assert choose_range(None, None) is None


def test_a_range_names_what_is_wrong() -> None:
    with pytest.raises(ValueError, match="positive and finite, got d = nan"):
        Range(math.nan, 0.1)
    with pytest.raises(ValueError, match="variance must be positive"):
        Range(1.0, 0.0)


def test_radius_range_variance() -> None:
    """sigma_d = d sigma_r / r."""
    rng = radius_range(LEVEL, 320.0, 240.0, 20.0, 0.5, R)
    assert rng is not None
    assert math.sqrt(rng.var) == pytest.approx(rng.d * 0.5 / 20.0)


def test_position_on_ray() -> None:
    """The ball at d along its ray, sigma_d along the ray and the pixel noise across it."""
    rng = Range(2.0, 0.04)
    xy, cov, z = position_on_ray(LEVEL, 320.0, 240.0, rng, 0.5)
    assert xy == pytest.approx([2.0, 0.0]) and z == pytest.approx(LEVEL.mount_height_m)
    assert cov[0, 0] == pytest.approx(0.04)  # straight ahead: x is along the ray
    assert cov[1, 1] == pytest.approx((2.0 * 0.5 / LEVEL.fx) ** 2, rel=1e-3)  # y across it


def test_no_ground_point_above_the_horizon() -> None:
    assert ground_range(LEVEL, 320.0, 200.0, R, 0.5, 0.01) is None
    located = locate_ball(LEVEL, 320.0, 200.0, R, 0.5, 0.01, None)
    assert located is None


@pytest.mark.parametrize("distance", [1.0, 2.0, 4.0])
def test_a_ball_on_the_ground_fuses_both_ranges(distance: float) -> None:
    """The simulator's pitched camera: the ground and the radius agree; the fused range is
    surer than either and within 2 % of the truth."""
    still = render_still(distance, 8.0, ball_hue=110, clutter=False)
    interval = detect_colour(still.image, AcdConfig(mode="rules"), PITCHED, R).interval
    det = detect_ball(still.image, interval, OdmConfig()).detection
    size = (det.radius_px, det.radius_sigma_px)
    located = locate_ball(PITCHED, det.u, det.v, R, 0.5, 0.01, size)
    assert located.source is RangeSource.FUSED
    fused_var = fuse_ranges(located.ground, located.radius).var
    assert fused_var < located.ground.var and fused_var < located.radius.var
    true = math.hypot(still.truth.x_m, still.truth.y_m)
    assert float(np.hypot(*located.xy)) == pytest.approx(true, rel=0.02)
    assert located.height_m == pytest.approx(R, abs=0.02)


def _run(config: BallPipelineConfig, camera, frames) -> list:
    pipeline = BallPipeline(config, camera)
    return [pipeline.on_frame(k * FRAME_NS, image) for k, image in enumerate(frames)]


@pytest.mark.parametrize(
    "centre", [(1.5, 0.0, 1.2), (1.2, 0.3, 1.45), (2.5, -0.3, 0.9), (3.0, 0.2, 1.3)]
)
def test_a_level_camera_facing_a_wall_tracks_by_the_radius(centre) -> None:
    """A hand-held level camera: the ray through a ball at eye height never meets the ground
    (or meets it far behind the ball); the radius ranges it, within 3 %."""
    frames = [ball_on_wall(LEVEL_CAMERA, centre, R, seed=k)[0] for k in range(4)]
    results = _run(WALL_CONFIG, LEVEL, frames)
    assert results[0].events[-1] == "ball acquired, range from radius"
    last = results[-1]
    assert last.state is TrackState.TRACKING and last.range_source is RangeSource.RADIUS
    assert last.track.x[:2] == pytest.approx(centre[:2], rel=0.03, abs=0.02)
    assert last.ball_height_m == pytest.approx(centre[2], abs=0.03)


def test_a_lifted_ball_seen_by_the_pitched_camera() -> None:
    """A ball held 0.35 m up, 1.5 m ahead: its ray meets the plane z = R far behind it. The ground
    range is far off; the radius range is taken, and the height reported."""
    centre = (1.5, 0.1, 0.35)
    frames = [ball_on_wall(DEFAULT_CAMERA, centre, R, hue=110, seed=k)[0] for k in range(4)]
    results = _run(WALL_CONFIG, PITCHED, frames)
    last = results[-1]
    det = last.odm.detection
    ground = PITCHED.pixel_to_ground(det.u, det.v, R)
    assert float(np.hypot(*ground)) > 1.3 * math.hypot(*centre[:2])  # the paper's range
    assert last.state is TrackState.TRACKING and last.range_source is RangeSource.RADIUS
    assert last.track.x[:2] == pytest.approx(centre[:2], rel=0.03, abs=0.02)
    assert last.ball_height_m == pytest.approx(centre[2], abs=0.03)


def test_the_track_follows_a_lifted_ball_in_its_window() -> None:
    """The prediction is projected at the ball's measured height, so the ODM's window around
    it finds the lifted ball as it moves."""
    path = [(1.5, 0.02 * k, 1.2 + 0.01 * k) for k in range(8)]
    frames = [ball_on_wall(LEVEL_CAMERA, c, R, seed=k)[0] for k, c in enumerate(path)]
    results = _run(replace(WALL_CONFIG, odm=OdmConfig(roi_fallback=False)), LEVEL, frames)
    assert all(r.state is TrackState.TRACKING for r in results)
    assert results[-1].track.x[1] == pytest.approx(path[-1][1], abs=0.03)
