"""Team tracking's maths: the field frame, covariance intersection, the covariance checks, the
team's bookkeeping (late, duplicate, rejected, gone) and the pose's drift."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tracklens.pipelines.ball.pose_drift import PoseDrift
from tracklens.pipelines.ball.team import (
    Estimate,
    covariance_fault,
    covariance_intersection,
    predict,
    to_field,
)
from tracklens.pipelines.ball.team_fusion import TeamFusion, TeamFusionConfig, Verdict
from tracklens.pipelines.odometry import OdometryReading

RNG_SEED = 7


def random_covariance(rng: np.random.Generator, scale: float) -> np.ndarray:
    A = rng.standard_normal((4, 4)) * scale
    return A @ A.T + np.eye(4) * scale**2 * 0.1


def psd(m: np.ndarray, tolerance: float = 1e-9) -> bool:
    return float(np.linalg.eigvalsh(0.5 * (m + m.T))[0]) >= -tolerance


def nees(errors: np.ndarray, P: np.ndarray) -> float:
    """Mean normalised estimation error squared: about the dimension for a consistent P."""
    info = np.linalg.inv(P)
    return float(np.mean(np.einsum("ni,ij,nj->n", errors, info, errors)))


@pytest.mark.parametrize("criterion", ["trace", "det"])
def test_ci_of_two_independent_estimates_is_consistent_and_never_beyond_the_kalman_fusion(
    criterion: str,
) -> None:
    rng = np.random.default_rng(RNG_SEED)
    Pa, Pb = random_covariance(rng, 0.3), random_covariance(rng, 0.2)
    truth = np.array([1.0, -2.0, 0.3, 0.1])
    n = 4000
    ea = rng.multivariate_normal(np.zeros(4), Pa, n)
    eb = rng.multivariate_normal(np.zeros(4), Pb, n)
    fused = covariance_intersection(
        [Estimate(0, truth + ea[0], Pa), Estimate(0, truth + eb[0], Pb)], criterion
    )
    w = fused.weights
    assert w.shape == (2,) and np.all(w >= 0) and math.isclose(w.sum(), 1.0)
    # The same weights on every draw: the fused error is linear in the two errors.
    infos = [np.linalg.inv(Pa), np.linalg.inv(Pb)]
    gain_a, gain_b = fused.P @ (w[0] * infos[0]), fused.P @ (w[1] * infos[1])
    errors = ea @ gain_a.T + eb @ gain_b.T
    assert nees(errors, fused.P) <= 4.0  # consistent: no more confident than the errors are
    kalman = np.linalg.inv(infos[0] + infos[1])
    assert psd(fused.P - kalman)  # never more confident than the independent optimum
    measure = np.trace if criterion == "trace" else np.linalg.det
    assert measure(fused.P) <= min(measure(Pa), measure(Pb)) + 1e-12  # and it does help


def test_ci_stays_consistent_with_correlated_estimates_where_the_kalman_fusion_is_not() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    P = random_covariance(rng, 0.25)
    n = 4000
    common = rng.multivariate_normal(np.zeros(4), 0.9 * P, n)  # the estimates share 90 %
    ea = common + rng.multivariate_normal(np.zeros(4), 0.1 * P, n)
    eb = common + rng.multivariate_normal(np.zeros(4), 0.1 * P, n)
    kalman_P = np.linalg.inv(2 * np.linalg.inv(P))  # as if independent: P / 2
    kalman_errors = 0.5 * (ea + eb)
    assert nees(kalman_errors, kalman_P) > 6.0  # overconfident: 4 expected
    fused = covariance_intersection([Estimate(0, ea[0], P), Estimate(0, eb[0], P)])
    infos = np.linalg.inv(P)
    errors = (ea * fused.weights[0] + eb * fused.weights[1]) @ (fused.P @ infos).T
    assert nees(errors, fused.P) <= 4.2


def test_ci_of_one_estimate_twice_claims_nothing_more() -> None:
    P = np.diag([0.04, 0.09, 0.5, 0.5])
    x = np.array([1.0, 2.0, 0.0, 0.0])
    fused = covariance_intersection([Estimate(0, x, P), Estimate(0, x, P)])
    np.testing.assert_allclose(fused.P, P, rtol=1e-6)  # a Kalman fusion would halve it
    np.testing.assert_allclose(fused.x, x)


def test_ci_of_three_picks_the_better_and_weights_on_the_simplex() -> None:
    good = Estimate(0, np.array([1.0, 1.0, 0.0, 0.0]), np.diag([0.01, 0.01, 0.1, 0.1]))
    poor = Estimate(0, np.array([1.5, 0.5, 0.0, 0.0]), np.diag([1.0, 1.0, 1.0, 1.0]))
    other = Estimate(0, np.array([1.1, 0.9, 0.0, 0.0]), np.diag([0.02, 0.5, 0.1, 0.1]))
    fused = covariance_intersection([good, poor, other])
    assert np.all(fused.weights >= 0) and math.isclose(fused.weights.sum(), 1.0)
    assert fused.weights[1] < 0.05  # the poor one adds next to nothing
    assert np.trace(fused.P) <= np.trace(good.P) + 1e-12


def test_ci_refuses_nothing_to_fuse_and_unknown_criteria() -> None:
    with pytest.raises(ValueError, match="no estimates"):
        covariance_intersection([])
    e = Estimate(0, np.zeros(4), np.eye(4))
    with pytest.raises(ValueError, match="criterion"):
        covariance_intersection([e, e], "volume")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("P", "reason"),
    [
        (np.diag([1.0, 1.0, 1.0, -1e-3]), "not positive definite"),
        (np.diag([1.0, 1.0, 1.0, 0.0]), "not positive definite"),
        (np.array([[1.0, 2.0], [2.0, 1.0]]), "shape"),
        (np.eye(4) + np.triu(np.ones((4, 4)), 1) * 0.1, "not symmetric"),
        (np.diag([1.0, np.nan, 1.0, 1.0]), "non-finite"),
    ],
)
def test_an_unusable_covariance_is_named(P: np.ndarray, reason: str) -> None:
    fault = covariance_fault(P)
    assert fault is not None and reason in fault


def test_a_usable_covariance_passes() -> None:
    assert covariance_fault(random_covariance(np.random.default_rng(1), 0.1)) is None


@pytest.mark.slow
def test_to_field_rotates_the_state_and_adds_the_pose_uncertainty() -> None:
    pose = (1.0, 2.0, math.pi / 2)
    x_r = np.array([2.0, 0.0, 0.5, 0.0])
    P_r = np.diag([0.01, 0.04, 0.1, 0.2])
    field = to_field(5, x_r, P_r, pose)
    np.testing.assert_allclose(field.x, [1.0, 4.0, 0.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(np.diag(field.P), [0.04, 0.01, 0.2, 0.1], atol=1e-12)
    # With the pose uncertain: against sampling (a heading error swings the far ball sideways)
    S = np.diag([0.01, 0.02, math.radians(3) ** 2])
    with_pose = to_field(5, x_r, P_r, pose, S)
    rng = np.random.default_rng(3)
    n = 20000
    tracks = rng.multivariate_normal(x_r, P_r, n)
    poses = rng.multivariate_normal(pose, S, n)
    samples = np.array(
        [to_field(0, t, P_r, tuple(p)).x for t, p in zip(tracks, poses, strict=True)]
    )
    np.testing.assert_allclose(np.cov(samples.T), with_pose.P, rtol=0.05, atol=1.5e-3)
    assert with_pose.P[0, 0] > field.P[0, 0] + 2.0**2 * S[2, 2] * 0.9  # 2 m lever arm


def test_predict_moves_by_the_velocity_and_grows_the_covariance_both_ways() -> None:
    e = Estimate(0, np.array([0.0, 0.0, 1.0, -0.5]), np.eye(4) * 0.01)
    ahead = predict(e, 500_000_000, accel_sigma=1.0)
    np.testing.assert_allclose(ahead.x, [0.5, -0.25, 1.0, -0.5])
    behind = predict(e, -500_000_000, accel_sigma=1.0)
    np.testing.assert_allclose(behind.x, [-0.5, 0.25, 1.0, -0.5])
    for moved in (ahead, behind):
        # position: 0.01 + dt^2 0.01 (velocity) + dt^4 / 4 (acceleration)
        assert math.isclose(moved.P[0, 0], 0.01 + 0.25 * 0.01 + 0.0625 / 4)
        assert math.isclose(moved.P[2, 2], 0.01 + 0.25)
        assert covariance_fault(moved.P) is None
    assert ahead.P[0, 2] > 0 > behind.P[0, 2]  # position and velocity correlate with dt's sign


def track(stamp_ns: int, px: float = 2.0) -> Estimate:
    return Estimate(stamp_ns, np.array([px, 0.0, 0.0, 0.0]), np.diag([0.01, 0.01, 0.2, 0.2]))


POSE = (0.0, 0.0, 0.0)
POSE_COV = np.diag([1e-4, 1e-4, 1e-4])


def test_the_team_ignores_late_and_duplicate_estimates_and_rejects_unusable_ones() -> None:
    team = TeamFusion(TeamFusionConfig(max_age_ns=500_000_000))
    now = 10_000_000_000
    assert team.receive("r2", track(now - 100_000_000), POSE, POSE_COV, now)[0] is Verdict.ACCEPTED
    verdict, reason = team.receive("r2", track(now - 100_000_000), POSE, POSE_COV, now)
    assert verdict is Verdict.DUPLICATE and "not newer" in reason
    verdict, reason = team.receive("r3", track(now - 600_000_000), POSE, POSE_COV, now)
    assert verdict is Verdict.LATE and "600 ms old" in reason
    bad = Estimate(now, np.zeros(4), np.diag([0.01, -0.01, 0.2, 0.2]))
    verdict, reason = team.receive("r4", bad, POSE, POSE_COV, now)
    assert verdict is Verdict.REJECTED and "not positive definite" in reason
    verdict, reason = team.receive("r5", track(now), POSE, np.zeros((3, 3)), now)
    assert verdict is Verdict.REJECTED and reason.startswith("pose covariance")
    assert set(team.latest) == {"r2"}
    assert team.counts == {"accepted": 1, "duplicate": 1, "late": 1, "rejected": 2}


def test_the_team_fuses_the_current_and_forgets_who_left() -> None:
    team = TeamFusion()
    now = 10_000_000_000
    team.receive("r2", track(now - 50_000_000, 2.0), (1.0, 0.0, 0.0), POSE_COV, now)
    team.receive("r3", track(now - 80_000_000, 1.0), (2.0, 0.0, 0.0), POSE_COV, now)
    own = to_field(now, track(now, 3.0).x, track(now).P, (0.0, 0.0, 0.0), POSE_COV)
    result = team.fuse(now, own, "r1")
    assert result is not None and result.members == ("r1", "r2", "r3")
    assert all(e.stamp_ns == now for e in result.inputs)  # brought to this robot's time
    np.testing.assert_allclose(result.fused.x[:2], [3.0, 0.0], atol=1e-6)
    assert team.leave("r3") and not team.leave("r3")
    assert team.fuse(now, None).members == ("r2",)  # type: ignore[union-attr]
    assert team.fuse(now + 600_000_000, None) is None  # r2's estimate has grown too old


def test_pose_drift_grows_with_motion_only_and_swings_sideways() -> None:
    drift = PoseDrift()
    start = drift.cov.copy()
    for k in range(20):  # standing still
        drift.on_odometry(OdometryReading(k * 30_000_000, 0.0, 0.0, 0.0))
    np.testing.assert_array_equal(drift.cov, start)
    for k in range(20, 120):  # 3 m straight ahead along x
        drift.on_odometry(OdometryReading(k * 30_000_000, (k - 19) * 0.03, 0.0, 0.0))
    grown = drift.cov
    assert grown[0, 0] > start[0, 0] and grown[2, 2] > start[2, 2]
    assert grown[1, 1] > grown[0, 0]  # the heading error adds to the lateral error
    assert covariance_fault(grown, 3) is None


# -- hostile team-mates ----------------------------------------------------------------------


def _estimate(stamp_ns: int, x: float, y: float, sigma: float = 0.05) -> Estimate:
    return Estimate(stamp_ns, np.array([x, y, 0.0, 0.0]), np.diag([sigma**2] * 2 + [0.01] * 2))


def test_a_robot_not_in_the_team_is_refused_and_an_outlier_is_rejected_and_dropped():
    fusion = TeamFusion(TeamFusionConfig(members=("robot1", "robot2", "robot3")))
    pose, cov = (0.0, 0.0, 0.0), np.diag([1e-4, 1e-4, 1e-5])
    verdict, reason = fusion.receive("robot9", _estimate(10, 1.0, 1.0), pose, cov, 10)
    assert verdict is Verdict.REFUSED and "'robot9' is not one of the team" in reason
    fusion.reference = _estimate(10, 2.0, 1.0)  # this robot sees the ball at (2, 1)
    assert fusion.receive("robot2", _estimate(10, 2.05, 1.0), pose, cov, 10)[0] is Verdict.ACCEPTED
    verdict, reason = fusion.receive("robot3", _estimate(11, 8.0, -3.0), pose, cov, 11)
    assert verdict is Verdict.REJECTED and "contradicts the team" in reason
    assert set(fusion.current(11)) == {"robot2"}
    # robot2, once accepted, then lies: rejected and dropped from the fusion
    verdict, _ = fusion.receive("robot2", _estimate(12, 6.0, 4.0), pose, cov, 12)
    assert verdict is Verdict.REJECTED and fusion.current(12) == {}
    # an uncertain estimate is not a contradiction: its covariance covers the distance
    fusion.reference = None
    uncertain = _estimate(13, 8.0, -3.0, 5.0)
    assert fusion.receive("robot3", uncertain, pose, cov, 13)[0] is Verdict.ACCEPTED


@pytest.mark.parametrize(
    ("x", "P", "pose", "reason"),
    [
        # finite and positive definite, singular once turned into the field frame: the run died
        (np.zeros(4), np.diag([3e38, 1e-45, 1.0, 1.0]), (0.0, 0.0, math.pi / 4), "variances"),
        (np.zeros(4), np.eye(4) * 1e-12, POSE, "variances"),  # claims to know it to a micron
        (np.array([5e3, 0.0, 0.0, 0.0]), np.eye(4), POSE, "beyond 1000 m"),
        (np.array([1.0, 0.0, 400.0, 0.0]), np.eye(4), POSE, "100 m/s"),
        (np.zeros(4), np.eye(4), (1e9, 0.0, 0.0), "pose (1e+09, 0) is beyond"),
    ],
)
def test_an_estimate_beyond_a_ball_or_a_robot_is_rejected(x, P, pose, reason) -> None:
    team = TeamFusion()
    verdict, why = team.receive("r2", Estimate(10, x, P), pose, POSE_COV, 10)
    assert verdict is Verdict.REJECTED and reason in why, why
    assert team.fuse(10) is None


def test_fusion_arithmetic_that_fails_is_a_rejection_not_the_run_s_end(monkeypatch) -> None:
    team = TeamFusion()
    team.reference = track(10, 2.0)

    def singular(*_):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(np.linalg, "solve", singular)
    verdict, reason = team.receive("r2", track(10, 2.0), POSE, POSE_COV, 10)
    assert verdict is Verdict.REJECTED and "Singular matrix" in reason


def test_an_estimate_from_the_future_is_rejected_and_the_real_ones_after_it_are_not() -> None:
    """Kept, a 2037 estimate made every real one after it "not newer": the team-mate blinded."""
    team = TeamFusion()
    now = 10_000_000_000
    verdict, reason = team.receive("r2", track(2_130_000_000 * 10**9), POSE, POSE_COV, now)
    assert verdict is Verdict.REJECTED and "ahead (limit 500 ms)" in reason
    assert team.receive("r2", track(now + 400_000_000), POSE, POSE_COV, now)[0] is Verdict.ACCEPTED
    later = now + 500_000_000
    assert team.receive("r2", track(later), POSE, POSE_COV, later)[0] is Verdict.ACCEPTED


def test_without_members_the_team_is_bounded_and_forgets_a_silent_name() -> None:
    team = TeamFusion(TeamFusionConfig(max_team=3))
    now = 10_000_000_000
    for name in ("a", "b", "c"):
        assert team.receive(name, track(now), POSE, POSE_COV, now)[0] is Verdict.ACCEPTED
    verdict, reason = team.receive("d", track(now), POSE, POSE_COV, now)
    assert verdict is Verdict.REFUSED and "the team is full (3 team-mates)" in reason
    assert team.receive("a", track(now + 1), POSE, POSE_COV, now)[0] is Verdict.ACCEPTED
    later = now + 6_000_000_000  # a, b and c silent for 6 s: ten times the 0.5 s age limit
    assert team.receive("d", track(later), POSE, POSE_COV, later)[0] is Verdict.ACCEPTED
    assert set(team.latest) == {"d"}
