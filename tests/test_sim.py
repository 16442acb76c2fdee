"""The embedded ball simulator: determinism, message order and rates, ground-truth consistency,
the scenarios' defining events, and what the rendered images look like in HSV."""

from __future__ import annotations

import math
import subprocess
import sys
from itertools import pairwise

import cv2
import numpy as np
import pytest
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import (
    DEFAULT_CAMERA,
    DEFAULT_SCENARIO,
    SCENARIOS,
    BallSimulator,
    BallTruth,
    render_still,
)

W, H = DEFAULT_CAMERA.width, DEFAULT_CAMERA.height


def _truths(name: str) -> list[BallTruth]:
    return list(BallSimulator(name).truths())


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index runs where flags is True."""
    out, start = [], None
    for i, f in enumerate([*flags.tolist(), False]):
        if f and start is None:
            start = i
        elif not f and start is not None:
            out.append((start, i))
            start = None
    return out


def _in_image(t: BallTruth) -> bool:
    return 0 <= t.u < W and 0 <= t.v < H


# -- API and messages --------------------------------------------------------------------


def test_scenarios_and_unknown_name() -> None:
    assert {"exp1", "exp2", "exp3", "range"} <= set(SCENARIOS)
    assert DEFAULT_SCENARIO == "exp1"
    for name, info in SCENARIOS.items():
        assert info.name == name
        assert 10.0 <= info.duration_s <= 20.0
        assert info.description
    with pytest.raises(ValueError, match=r"'nope'.*exp1.*exp2.*exp3.*range"):
        BallSimulator("nope")


def test_camera_is_the_papers() -> None:
    cam = BallSimulator().camera
    assert (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy) == (640, 480, 320, 320, 320, 240)
    assert (cam.mount_height_m, cam.pitch_deg, cam.fps) == (0.80, 40.0, 30.0)
    assert BallSimulator().ball_radius_m == pytest.approx(0.11)


@pytest.mark.slow
def test_stream_order_and_rates() -> None:
    msgs = list(BallSimulator("exp3", ball_hue=40).stream(1.0))
    stamps = [m.stamp_ns for m in msgs]
    assert stamps == sorted(stamps)
    odom = [m for m in msgs if isinstance(m, Odometry)]
    frames = [m for m in msgs if isinstance(m, CameraFrame)]
    assert len(odom) == 34  # 0, 30, ..., 990 ms
    assert len(frames) == 30
    assert {b - a for a, b in pairwise(m.stamp_ns for m in odom)} == {30_000_000}
    assert {b - a for a, b in pairwise(f.stamp_ns for f in frames)} <= {33_333_333, 33_333_334}
    for k, f in enumerate(frames):
        i = msgs.index(f)
        truth = msgs[i + 1]
        assert isinstance(truth, BallTruth)
        assert truth.stamp_ns == f.stamp_ns and truth.frame == k
        assert f.camera_id == "ball"
        assert f.image.shape == (480, 640, 3) and f.image.dtype == np.uint8
    # at equal stamps (every 300 ms) the odometry comes first
    assert isinstance(msgs[0], Odometry) and isinstance(msgs[1], CameraFrame)


@pytest.mark.slow
def test_deterministic_for_a_seed() -> None:
    def run(seed: int) -> list:
        return list(BallSimulator("exp2", ball_hue=120, seed=seed).stream(0.4))

    a, b, c = run(3), run(3), run(4)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, CameraFrame):
            assert np.array_equal(x.image, y.image)
        else:
            assert x == y
    imgs_a = [m.image for m in a if isinstance(m, CameraFrame)]
    imgs_c = [m.image for m in c if isinstance(m, CameraFrame)]
    assert not np.array_equal(imgs_a[0], imgs_c[0])  # the noise follows the seed


@pytest.mark.slow
def test_truths_and_odometry_helpers_match_the_stream() -> None:
    sim = BallSimulator("exp3", seed=5)
    msgs = list(sim.stream(0.5))
    assert [m for m in msgs if isinstance(m, BallTruth)] == list(sim.truths(0.5))
    assert [m for m in msgs if isinstance(m, Odometry)] == list(sim.odometry(0.5))


@pytest.mark.slow
def test_drivers_do_not_import_pipelines_or_app() -> None:
    code = (
        "import sys, drivers.sim; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('pipelines', 'app')]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# -- ground truth ---------------------------------------------------------------------------


def _independent_projection(x: float, y: float, z: float) -> tuple[float, float]:
    """Robot-frame point -> pixel with cv2.projectPoints and a rotation built from Rodrigues
    vectors (not the simulator's code path)."""
    cam = DEFAULT_CAMERA
    # robot (x fwd, y left, z up) -> level optical (x right, y down, z fwd) ...
    level = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    # ... then tilt the camera down: a rotation about its own x axis
    tilt, _ = cv2.Rodrigues(np.array([math.radians(cam.pitch_deg), 0.0, 0.0]))
    R = tilt @ level
    rvec, _ = cv2.Rodrigues(R)
    tvec = -R @ np.array([0.0, 0.0, cam.mount_height_m])
    K = np.array([[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
    px, _ = cv2.projectPoints(np.array([[x, y, z]]), rvec, tvec, K, None)
    return float(px[0, 0, 0]), float(px[0, 0, 1])


def test_independent_projection_sanity() -> None:
    # the optical axis meets the ground h / tan(pitch) ahead, at the principal point
    d = 0.80 / math.tan(math.radians(40.0))
    assert _independent_projection(d, 0.0, 0.0) == pytest.approx((320.0, 240.0), abs=1e-9)
    # a point to the left appears left of centre; a nearer point lower in the image
    assert _independent_projection(d, 0.5, 0.0)[0] < 320.0
    assert _independent_projection(0.5 * d, 0.0, 0.0)[1] > 240.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exp2", "exp3"])
def test_truth_pixel_matches_independent_projection(name: str) -> None:
    checked = 0
    for t in _truths(name)[::7]:
        if not math.isfinite(t.u):
            continue
        u, v = _independent_projection(t.x_m, t.y_m, 0.11)
        assert (t.u, t.v) == pytest.approx((u, v), abs=1e-6)
        checked += 1
    assert checked > 20


@pytest.mark.slow
def test_truth_robot_frame_and_velocity_consistency() -> None:
    tr = _truths("range")
    for t in tr:  # the robot stands at its start; the ball rolls along its x axis
        assert (t.robot_x, t.robot_y, t.robot_theta) == (tr[0].robot_x, tr[0].robot_y, 0.0)
        assert t.y_m == pytest.approx(0.0, abs=1e-9)
    x = np.array([t.x_m for t in tr])
    vx = np.array([t.vx for t in tr])
    np.testing.assert_allclose(np.gradient(x, 1 / 30)[1:-1], vx[1:-1], atol=0.02)
    # a ball lying still in the world has zero world velocity whatever the robot does
    assert all(abs(t.vx) < 1e-9 and abs(t.vy) < 1e-9 for t in _truths("exp2"))


@pytest.mark.parametrize("distance", [1.0, 2.0, 3.5, 6.0])
def test_still_mask_centroid_and_radius(distance: float) -> None:
    s = render_still(distance, 0.0, ball_hue=10)
    assert s.truth.distance_m == pytest.approx(distance)
    assert s.truth.visible_fraction == pytest.approx(1.0)
    ys, xs = np.nonzero(s.ball_mask)
    assert math.hypot(xs.mean() - s.truth.u, ys.mean() - s.truth.v) < 0.5
    r_eq = math.sqrt(s.ball_mask.sum() / math.pi)
    assert r_eq == pytest.approx(s.truth.radius_px, rel=0.03, abs=0.3)
    # small-sphere approximation: f tan(asin(R / D)) / cos(phi)^1.5, phi off the optical axis
    D = math.hypot(distance, 0.80 - 0.11)
    cos_phi = 320 / math.sqrt(320**2 + (s.truth.u - 320) ** 2 + (s.truth.v - 240) ** 2)
    approx = 320 * math.tan(math.asin(0.11 / D)) / cos_phi**1.5
    assert s.truth.radius_px == pytest.approx(approx, rel=0.02)


def test_still_off_axis_and_clutter_never_hides_the_ball() -> None:
    for d, b in [(1.5, 30.0), (4.0, -25.0), (8.0, 15.0)]:
        s = render_still(d, b, ball_hue=150)
        assert s.truth.bearing_rad == pytest.approx(math.radians(b))
        assert s.truth.visible_fraction == pytest.approx(1.0)
        assert _in_image(s.truth)
        ys, xs = np.nonzero(s.ball_mask)
        # the silhouette's centroid is not exactly the centre's projection off-axis
        # (perspective), but close
        assert math.hypot(xs.mean() - s.truth.u, ys.mean() - s.truth.v) < 1.5


def _hue_error(h: np.ndarray, want: int) -> np.ndarray:
    d = np.abs(h.astype(int) - want) % 180
    return np.minimum(d, 180 - d)


@pytest.mark.parametrize("hue", [0, 15, 30, 100, 130, 175])
@pytest.mark.parametrize("light", [1.0, 0.5])
def test_ball_pixels_have_the_requested_hue(hue: int, light: float) -> None:
    s = render_still(2.5, 5.0, ball_hue=hue, light=light, seed=hue)
    hsv = cv2.cvtColor(s.image, cv2.COLOR_BGR2HSV)
    inner = cv2.erode(s.ball_mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    err = _hue_error(hsv[..., 0][inner], hue)
    assert np.median(err) <= 2
    assert np.mean(err <= 5) > 0.9
    assert np.median(hsv[..., 1][inner]) > 190


def test_image_looks_like_the_field() -> None:
    s = render_still(3.0, 0.0, ball_hue=0)
    hsv = cv2.cvtColor(s.image, cv2.COLOR_BGR2HSV)
    h, sat, val = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    green = (h >= 50) & (h <= 66) & (sat > 100)
    white = (sat < 50) & (val > 150)
    black = val < 45
    assert green.mean() > 0.6
    assert 0.005 < white.mean() < 0.2
    assert black.mean() > 0.01
    bare = render_still(3.0, 0.0, ball_hue=0, clutter=False)
    assert (cv2.cvtColor(bare.image, cv2.COLOR_BGR2HSV)[..., 2] < 45).mean() < black.mean() / 4
    dim = render_still(3.0, 0.0, ball_hue=0, light=0.5)
    ratio = dim.image.mean() / s.image.mean()
    assert 0.45 < ratio < 0.55


def test_noise_level() -> None:
    a = render_still(3.0, ball_hue=0, seed=1).image.astype(float)
    b = render_still(3.0, ball_hue=0, seed=2).image.astype(float)
    sigma = (a - b).std() / math.sqrt(2)
    assert 2.0 < sigma < 4.0


# -- scenarios ------------------------------------------------------------------------------


@pytest.mark.slow
def test_exp1_short_occlusion() -> None:
    tr = _truths("exp1")
    vis = np.array([t.visible_fraction for t in tr])
    assert vis[0] == 1.0 and vis[-1] == 1.0
    assert all(_in_image(t) for t in tr)  # the ball never leaves the view: only occluded
    hidden = _runs(vis == 0.0)
    assert len(hidden) == 1
    a, b = hidden[0]
    assert 0.5 <= (b - a) / 30 <= 1.0
    d = np.array([t.distance_m for t in tr])
    assert d.min() >= 1.0 and d.max() <= 5.0
    assert all((t.robot_x, t.robot_y, t.robot_theta) == (-5.0, 0.5, 0.0) for t in tr)


@pytest.mark.slow
def test_exp2_ball_leaves_and_reenters_the_view() -> None:
    tr = _truths("exp2")
    vis = np.array([t.visible_fraction for t in tr])
    assert vis[:30].min() == 1.0 and vis[-30:].min() == 1.0
    gone = _runs(vis == 0.0)
    assert len(gone) == 1 and (gone[0][1] - gone[0][0]) / 30 > 3.0
    assert not any(_in_image(t) for t in tr[gone[0][0] : gone[0][1]])
    turned = np.unwrap([t.robot_theta for t in tr])
    assert turned[-1] - turned[0] == pytest.approx(2 * math.pi, abs=1e-6)
    d = np.array([t.distance_m for t in tr])
    np.testing.assert_allclose(d, d[0], atol=1e-9)


@pytest.mark.slow
def test_exp3_both_move_and_the_ball_stays_in_view() -> None:
    tr = _truths("exp3")
    assert all(_in_image(t) and t.visible_fraction > 0.9 for t in tr)
    path = sum(math.hypot(b.robot_x - a.robot_x, b.robot_y - a.robot_y) for a, b in pairwise(tr))
    assert path > 3.0
    assert max(math.hypot(t.vx, t.vy) for t in tr) > 0.5


@pytest.mark.slow
def test_range_run_goes_from_half_a_metre_to_nine() -> None:
    tr = _truths("range")
    d = np.array([t.distance_m for t in tr])
    assert d[0] == pytest.approx(0.5, abs=1e-6) and d[-1] == pytest.approx(9.0, abs=1e-6)
    assert (np.diff(d) >= -1e-9).all()
    assert all(t.visible_fraction > 0.99 for t in tr)


# -- odometry -------------------------------------------------------------------------------


@pytest.mark.slow
def test_odometry_drifts_but_stays_close() -> None:
    sim = BallSimulator("exp3", seed=2)
    odom = list(sim.odometry())
    truth = {t.stamp_ns: t for t in sim.truths()}
    pairs = [(o, truth[o.stamp_ns]) for o in odom if o.stamp_ns in truth]
    assert len(pairs) > 50
    pos_err = [math.hypot(o.x - t.robot_x, o.y - t.robot_y) for o, t in pairs]
    ang_err = [abs(math.remainder(o.theta - t.robot_theta, 2 * math.pi)) for o, t in pairs]
    assert pos_err[0] == 0.0 and ang_err[0] == 0.0  # the odometry frame is the field at start
    assert max(pos_err) > 0.005  # it drifts ...
    assert max(pos_err) < 0.3 and max(ang_err) < math.radians(5)  # ... but not far
    # velocities are the true ones plus a little noise
    assert any(abs(o.vx) > 0.3 for o in odom)


def test_odometry_of_a_still_robot_does_not_move() -> None:
    odom = list(BallSimulator("exp1", seed=1).odometry(3.0))
    assert len({(o.x, o.y, o.theta) for o in odom}) == 1
    assert all(abs(o.vx) < 0.06 and abs(o.omega) < 0.06 for o in odom)
    assert odom[1].vx != 0.0  # a little velocity noise
