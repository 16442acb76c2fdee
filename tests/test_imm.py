"""The IMM tracker: it is the CV filter when its models agree, its mode probabilities follow a
kick, it beats the CV filter after the kicks scenario's kicks, and it is chosen by the config."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from scipy.linalg import expm
from tracklens.app.config import ConfigError, load_pipeline_config, load_world
from tracklens.app.sources.conversions import odometry_reading, pinhole_from_sim
from tracklens.blueprints import ball
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import BallSimulator, BallTruth
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.imm import ImmTracker, markov_matrix, stationary_probabilities
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.result import IMM_MODELS, BallFrameResult, TrackState
from tracklens.pipelines.ball.tracker import BallTracker, ImmConfig, TrackerConfig, rotation
from tracklens.pipelines.odometry import OdometryReading

from tests.rrd import Recording

STEP_NS = 30_000_000
FRAME_NS = 33_333_333
REPO = Path(__file__).resolve().parents[1]


def imm_config(**imm: float) -> TrackerConfig:
    return TrackerConfig(model="imm", imm=ImmConfig(**imm))


# -- the Markov chain ---------------------------------------------------------------------------


def test_markov_matrix_is_a_chain_over_time() -> None:
    stays = (2.0, 0.1)
    np.testing.assert_allclose(markov_matrix(0.0, *stays), np.eye(2))
    m = markov_matrix(0.03, *stays)
    np.testing.assert_allclose(m.sum(axis=1), 1.0)
    # The chain's generator: leave cv at 1/2 per second, the manoeuvre at 1/0.1.
    generator = np.array([[-0.5, 0.5], [10.0, -10.0]])
    np.testing.assert_allclose(m, expm(generator * 0.03))
    # Chapman-Kolmogorov: two steps are one step of their summed length.
    np.testing.assert_allclose(
        markov_matrix(0.03, *stays) @ markov_matrix(0.0433, *stays), markov_matrix(0.0733, *stays)
    )
    pi = stationary_probabilities(*stays)
    np.testing.assert_allclose(pi @ m, pi)


# -- the IMM against the CV filter ----------------------------------------------------------------


def drive(tracker: BallTracker | ImmTracker, seed: int, n: int = 150) -> list[tuple]:
    """A ball under random accelerations seen from a robot driving and turning, with noisy
    measurements at camera frames between odometry samples, and one wild measurement."""
    rng = np.random.default_rng(seed)
    R = np.diag([0.02**2, 0.01**2])
    ball_world, v = np.array([3.0, 0.5]), np.array([0.3, -0.2])
    tracker.on_odometry(OdometryReading(0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.3))
    tracker.start(0, ball_world + rng.multivariate_normal([0, 0], R), R)
    out = []
    for k in range(1, n + 1):
        stamp = k * STEP_NS
        theta = 0.3 * stamp * 1e-9
        x = 0.5 * stamp * 1e-9
        tracker.on_odometry(OdometryReading(stamp, x, 0.0, theta, 0.5, 0.0, 0.3))
        frame_stamp = stamp + 12_000_000
        v = v + rng.normal(0.0, 1.0, 2) * 0.03
        ball_world = ball_world + v * 0.03
        tracker.predict_to(frame_stamp)
        pose_xy = np.array([x, 0.0])
        z = rotation(-theta) @ (ball_world - pose_xy) + rng.multivariate_normal([0, 0], R)
        if k == 90:
            z = z + np.array([3.0, -2.0])  # every model's gate rejects this one
        innovation, used = tracker.update(z, R)
        out.append((tracker.estimate(), innovation, used))
    return out


@pytest.mark.slow
def test_with_identical_models_the_imm_is_the_cv_filter() -> None:
    config = TrackerConfig(accel_sigma=1.0)
    same = dataclasses.replace(config, model="imm", imm=ImmConfig(manoeuvre_accel_sigma=1.0))
    cv_run, imm_run = drive(BallTracker(config), seed=4), drive(ImmTracker(same), seed=4)
    assert [u for *_, u in cv_run].count(False) == 1
    for (e_cv, i_cv, u_cv), (e_imm, i_imm, u_imm) in zip(cv_run, imm_run, strict=True):
        assert u_cv == u_imm
        np.testing.assert_allclose(e_imm.x, e_cv.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(e_imm.P, e_cv.P, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(i_imm.y, i_cv.y, rtol=1e-9, atol=1e-12)
        assert i_imm.nis == pytest.approx(i_cv.nis, rel=1e-9)


@pytest.mark.slow
def test_different_models_give_a_different_estimate() -> None:
    """The comparison above has teeth: a manoeuvre model that differs changes the estimate."""
    cv_run = drive(BallTracker(TrackerConfig()), seed=4)
    imm_run = drive(ImmTracker(imm_config()), seed=4)
    gap = max(float(np.abs(a[0].x - b[0].x).max()) for a, b in zip(cv_run, imm_run, strict=True))
    assert gap > 1e-3


def kicked_ball_run(tracker: ImmTracker) -> list[tuple[float, float]]:
    """A still robot; the ball rolls at 0.5 m/s, is kicked to 2 m/s sideways at 2 s, rolls on.
    Returns (time s, P(manoeuvre)) after each update; checks the probabilities' sum throughout."""
    rng = np.random.default_rng(1)
    R = np.eye(2) * 0.01**2
    p, v = np.array([2.0, 0.0]), np.array([0.5, 0.0])
    tracker.on_odometry(OdometryReading(0, 0.0, 0.0, 0.0))
    tracker.start(0, p, R)
    out, odom_ns = [], 0
    for k in range(1, 121):  # 4 s of frames
        stamp = k * FRAME_NS
        while odom_ns + STEP_NS <= stamp:
            odom_ns += STEP_NS
            tracker.on_odometry(OdometryReading(odom_ns, 0.0, 0.0, 0.0))
            assert sum(tracker.mode_probabilities().values()) == pytest.approx(1.0)
        t = stamp * 1e-9
        if k == 60:
            v = np.array([0.5, 2.0])  # the kick, between frames 59 and 60
        p = p + v * FRAME_NS * 1e-9
        tracker.predict_to(stamp)
        _, used = tracker.update(p + rng.normal(0.0, 0.01, 2), R)
        assert used
        probabilities = tracker.mode_probabilities()
        assert set(probabilities) == set(IMM_MODELS)
        assert sum(probabilities.values()) == pytest.approx(1.0)
        out.append((t, probabilities["manoeuvre"]))
    return out


def test_mode_probabilities_move_to_the_manoeuvre_model_after_a_kick_and_back() -> None:
    run = kicked_ball_run(ImmTracker(imm_config()))
    before = [pm for t, pm in run if 1.0 < t < 1.99]
    during = [pm for t, pm in run if 2.0 <= t < 2.3]
    after = [pm for t, pm in run if t > 3.0]
    assert max(before) < 0.1
    assert max(during) > 0.5  # measured 0.78, falling back within 0.2 s
    assert max(after) < 0.1


def test_a_kick_passes_the_gate_of_the_manoeuvre_model() -> None:
    """A measurement the quiet model's gate rejects but the manoeuvre model's accepts is used;
    one that every model rejects is not, and leaves the estimate alone."""
    R = np.eye(2) * 0.01**2
    # A wide manoeuvre model, so that the gates of the two models are far apart.
    cv, imm = BallTracker(TrackerConfig()), ImmTracker(imm_config(manoeuvre_accel_sigma=60.0))
    for tracker in (cv, imm):
        tracker.on_odometry(OdometryReading(0, 0.0, 0.0, 0.0))
        tracker.start(0, np.array([2.0, 0.0]), R)
        for k in range(1, 31):
            tracker.on_odometry(OdometryReading(k * STEP_NS, 0.0, 0.0, 0.0))
            tracker.update(np.array([2.0, 0.0]), R)
        tracker.on_odometry(OdometryReading(31 * STEP_NS, 0.0, 0.0, 0.0))
    kicked = np.array([2.0, 0.06])
    assert not cv.update(kicked, R)[1]
    innovation, used = imm.update(kicked, R)
    assert used and innovation.nis > TrackerConfig().gate_nis
    before = imm.estimate().x
    assert not imm.update(np.array([4.0, 2.0]), R)[1]
    np.testing.assert_array_equal(imm.estimate().x, before)


# -- the kicks scenario, end to end ---------------------------------------------------------------


def run_both(scenario: str, duration_s: float) -> tuple[dict, list[BallTruth]]:
    sim = BallSimulator(scenario, seed=0)
    camera = pinhole_from_sim(sim.camera)
    pipelines = {
        model: BallPipeline(BallPipelineConfig(tracker=TrackerConfig(model=model)), camera)
        for model in ("cv", "imm")
    }
    results: dict[str, list[BallFrameResult]] = {model: [] for model in pipelines}
    truths = []
    for m in sim.stream(duration_s):
        if isinstance(m, Odometry):
            for p in pipelines.values():
                p.on_odometry(odometry_reading(m))
        elif isinstance(m, CameraFrame):
            for model, p in pipelines.items():
                results[model].append(p.on_frame(m.stamp_ns, m.image))
        elif isinstance(m, BallTruth):
            truths.append(m)
    return results, truths


@pytest.mark.slow
def test_after_kicks_the_imm_tracks_closer_than_the_cv_filter() -> None:
    # The first two kicks and a dead stop (5.5 s). Measured (seed 0): in the 0.5 s after each,
    # mean error CV 6.7 cm, IMM 1.8 cm.
    results, truths = run_both("kicks", 5.5)
    kicks = [b.frame for a, b in itertools.pairwise(truths) if jump(a, b) > 0.2]
    assert len(kicks) == 3
    after = sorted({k for f in kicks for k in range(f, min(f + 15, len(truths)))})

    def mean_error(rows: list[BallFrameResult]) -> float:
        errors = [error(rows[k], truths[k]) for k in after]
        return float(np.mean(errors))

    cv, imm = mean_error(results["cv"]), mean_error(results["imm"])
    assert imm < 0.025
    assert imm < 0.5 * cv, f"IMM {imm * 100:.1f} cm vs CV {cv * 100:.1f} cm after the kicks"
    assert all(r.mode_probabilities is None for r in results["cv"])
    tracked = [r for r in results["imm"] if r.state is TrackState.TRACKING]
    assert all(sum(r.mode_probabilities.values()) == pytest.approx(1.0) for r in tracked)
    assert max(results["imm"][k].mode_probabilities["manoeuvre"] for k in after) > 0.5


def jump(a: BallTruth, b: BallTruth) -> float:
    return math.hypot(b.vx - a.vx, b.vy - a.vy)


def error(result: BallFrameResult, truth: BallTruth) -> float:
    return float(np.hypot(result.track.x[0] - truth.x_m, result.track.x[1] - truth.y_m))


@pytest.mark.slow
def test_the_kicks_scenario_has_kicks_stops_and_rolls_with_friction() -> None:
    truths = list(BallSimulator("kicks").truths())
    assert all(t.visible_fraction == 1.0 and 0 <= t.u < 640 and 0 <= t.v < 480 for t in truths)
    jumps = [b for a, b in itertools.pairwise(truths) if jump(a, b) > 0.2]
    stops = [b for b in jumps if math.hypot(b.vx, b.vy) < 1e-9]
    assert (len(jumps), len(stops)) == (8, 2)
    assert max(math.hypot(t.vx, t.vy) for t in truths) > 2.0
    # Between events the ball slows at the friction's 0.4 m/s^2, and the truth position moves
    # by the truth velocity (exact truth).
    for a, b in itertools.pairwise(truths):
        if jump(a, b) > 0.2 or math.hypot(a.vx, a.vy) < 0.02:
            continue
        dt = (b.stamp_ns - a.stamp_ns) * 1e-9
        assert math.hypot(a.vx, a.vy) - math.hypot(b.vx, b.vy) == pytest.approx(0.4 * dt, rel=1e-3)
        mid = np.array([a.vx + b.vx, a.vy + b.vy]) / 2
        np.testing.assert_allclose([b.x_m - a.x_m, b.y_m - a.y_m], mid * dt, atol=1e-9)


# -- configuration and logging ----------------------------------------------------------------


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "p.toml"
    path.write_text(text)
    return path


def test_the_config_selects_the_tracker(tmp_path: Path) -> None:
    world = load_world(REPO / "app" / "default_camera.toml")
    camera = world.camera
    assert isinstance(BallPipeline(load_pipeline_config(None, world), camera).tracker, ImmTracker)
    text = (
        '[ball.tracker]\nmodel = "imm"\naccel_sigma = 0.8\n'
        "[ball.tracker.imm]\nmanoeuvre_accel_sigma = 25.0\nmanoeuvre_mean_stay_s = 0.2\n"
    )
    config = load_pipeline_config(write(tmp_path, text), world)
    assert config.tracker.model == "imm" and config.tracker.accel_sigma == 0.8
    assert config.tracker.imm == ImmConfig(manoeuvre_accel_sigma=25.0, manoeuvre_mean_stay_s=0.2)
    assert isinstance(BallPipeline(config, camera).tracker, ImmTracker)
    cv = load_pipeline_config(write(tmp_path, '[ball.tracker]\nmodel = "cv"\n'), world)
    assert isinstance(BallPipeline(cv, camera).tracker, BallTracker)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ('[ball.tracker]\nmodel = "kalman"\n', ["[ball.tracker]", "model", "'cv' or 'imm'"]),
        ("[ball.tracker]\nmodel = 2\n", ["ball.tracker.model", "string"]),
        (
            "[ball.tracker.imm]\nmanoeuvre_mean_stay_s = 0.0\n",
            ["ball.tracker.imm.manoeuvre_mean_stay_s", "out of range"],
        ),
        ("[ball.tracker.imm]\nmanoeuvre_accel_sigma = -1.0\n", ["manoeuvre_accel_sigma"]),
        ("[ball.tracker.imm]\nstay = 1.0\n", ["unknown key 'ball.tracker.imm.stay'"]),
    ],
)
def test_bad_tracker_configs_name_the_key(tmp_path: Path, text: str, words: list[str]) -> None:
    world = load_world(REPO / "app" / "default_camera.toml")
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_pipeline_config(path, world)
    for word in [str(path), *words]:
        assert word in str(err.value)


def test_model_probabilities_are_plotted_and_cleared_without_the_imm(tmp_path: Path) -> None:
    path = tmp_path / "imm.rrd"
    rec = rr.RecordingStream("tracklens_test_imm")
    rec.save(path)
    ball.log_static(rec)
    image = np.zeros((48, 64, 3), np.uint8)
    for frame, probabilities in enumerate([{"cv": 0.9, "manoeuvre": 0.1}, None]):
        rec.set_time("frame", sequence=frame)
        result = BallFrameResult(
            frame, frame, TrackState.SEARCHING, None, None, None, None, None, None, None,
            mode_probabilities=probabilities,
        )  # fmt: skip
        ball.log_frame(rec, result, image)
    rec.flush()
    rec.disconnect()
    recording = Recording(path)
    for model, p in (("cv", 0.9), ("manoeuvre", 0.1)):
        entity = f"{ball.MODEL_PROBABILITY}/{model}"
        assert entity == f"ball/plots/model_probability/{model}"
        assert recording.frames_with(entity, "Scalars:scalars") == [0]
        assert recording.value_at(entity, "Scalars:scalars", 0) == [pytest.approx(p)]
        assert 1 in recording.frames_with(entity, "Clear:is_recursive")
        assert recording.values(entity, "SeriesLines:names", static=True) == [[f"P({model})"]]
