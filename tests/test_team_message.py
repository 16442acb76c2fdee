"""The team's wire format and the team scenario: round trips, sizes, bad payloads; robot 1 hidden
for a stretch while its team-mates see the ball."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from tracklens.app.commands.sim_team import field_truth, team_simulators
from tracklens.drivers.sim.team import TEAM_SCENARIOS, build_team
from tracklens.drivers.team_link import check_robot_name, estimate_key
from tracklens.drivers.team_message import (
    ESTIMATE_SIZE,
    VERSION,
    SimBallTruth,
    TeamBallMessage,
    TeamMessageError,
    decode_estimate,
    decode_truth,
    encode_estimate,
    encode_truth,
)


def message(P: np.ndarray | None = None) -> TeamBallMessage:
    rng = np.random.default_rng(2)
    A = rng.standard_normal((4, 4)) * 0.1
    return TeamBallMessage(
        41,
        1_700_000_000_123_456_789,
        "coasting",
        np.array([2.5, -0.4, 0.3, 0.05]),
        A @ A.T + np.eye(4) * 1e-3 if P is None else P,
        (-3.0, -0.5, 0.17),
        np.diag([4e-4, 4e-4, 3e-4]),
    )


def test_an_estimate_round_trips_in_106_bytes_to_float32_precision() -> None:
    sent = message()
    payload = encode_estimate(sent)
    assert len(payload) == ESTIMATE_SIZE == 106
    got = decode_estimate(payload)
    assert (got.sequence, got.stamp_ns, got.track_state) == (41, sent.stamp_ns, "coasting")
    np.testing.assert_allclose(got.x, sent.x, rtol=1e-6)
    np.testing.assert_allclose(got.P, sent.P, rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(got.P, got.P.T)
    np.testing.assert_allclose(got.pose, sent.pose, rtol=1e-6)
    np.testing.assert_allclose(got.pose_cov, sent.pose_cov, rtol=1e-6)


def test_a_non_positive_definite_covariance_travels_as_sent_to_be_judged() -> None:
    P = np.diag([0.01, -0.02, 0.1, 0.1])
    assert np.linalg.eigvalsh(decode_estimate(encode_estimate(message(P))).P)[0] < 0


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (b"\x01" * 20, "20 bytes"),
        (bytes([VERSION + 1]) + encode_estimate(message())[1:], "version 2"),
        (encode_estimate(message())[:1] + b"\x07" + encode_estimate(message())[2:], "track state"),
    ],
)
def test_a_payload_that_is_not_an_estimate_is_named(payload: bytes, reason: str) -> None:
    with pytest.raises(TeamMessageError, match=reason):
        decode_estimate(payload)


def test_truth_round_trips_and_bad_track_states_and_names_are_refused() -> None:
    truth = SimBallTruth(5, 1.25, -0.5, 0.3, 0.0)
    got = decode_truth(encode_truth(truth))
    assert got.stamp_ns == 5 and np.allclose((got.x, got.y, got.vx, got.vy), (1.25, -0.5, 0.3, 0))
    with pytest.raises(TeamMessageError, match="bytes"):
        decode_truth(b"")
    with pytest.raises(ValueError, match="track state"):
        encode_estimate(dataclasses.replace(message(), track_state="lost"))
    assert estimate_key(check_robot_name("robot2")) == "team/robot2/ball"
    for bad in ("2robot", "robot/2", "team*", ""):
        with pytest.raises(ValueError, match="robot name"):
            check_robot_name(bad)


@pytest.mark.slow
def test_robot_1_is_hidden_for_the_stated_stretch_while_its_team_mates_see_the_ball() -> None:
    info = TEAM_SCENARIOS["team"]
    start, end = info.occluded
    sims = team_simulators("team", 3, seed=0, fps=10.0)
    seen = {
        name: [(t.stamp_ns, t.visible_fraction) for t in sim.truths()] for name, sim in sims.items()
    }
    first = seen["robot1"][0][0]
    hidden = [(s - first) / 1e9 for s, v in seen["robot1"] if v < 0.5]
    assert hidden and abs(hidden[0] - start) < 0.15 and abs(hidden[-1] - end) < 0.15
    assert len(hidden) >= 10 * (end - start) - 1  # one stretch, not a flicker
    for name in ("robot2", "robot3"):
        assert min(v for _, v in seen[name]) > 0.9, name
    # every robot's truth puts the one ball at the same field point
    truths = [next(iter(sim.truths())) for sim in sims.values()]
    points = np.array([(field_truth(t).x, field_truth(t).y) for t in truths])
    np.testing.assert_allclose(points - points[0], 0.0, atol=1e-9)


def test_team_scenarios_and_rates_are_checked() -> None:
    with pytest.raises(ValueError, match="unknown team scenario"):
        build_team("exp9", 3)
    with pytest.raises(ValueError, match="1 to 4 robots"):
        build_team("team", 5)
    with pytest.raises(ValueError, match="--fps"):
        team_simulators("team", 2, seed=0, fps=0.0)
