"""The evaluation's metrics on hand-made tracks against hand-made truth: known numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tracklens.app.eval import metrics


def test_longest_stretch_bridges_short_gaps_only():
    ok = [True, True, False, True, True] + [False] * 7 + [True] * 3
    assert metrics.longest_stretch(ok, max_gap=5) == (0, 4)
    assert metrics.longest_stretch(ok, max_gap=7) == (0, 14)
    assert metrics.longest_stretch([False, False]) is None


def test_tracked_within_ten_percent_with_a_floor():
    truth = np.array([[5.0, 0.0], [5.0, 0.0], [0.5, 0.0], [0.5, 0.0], [3.0, 4.0]])
    est = np.array([[5.4, 0.0], [5.6, 0.0], [0.58, 0.0], [0.62, 0.0], [np.nan, np.nan]])
    assert metrics.tracked_within(est, truth).tolist() == [True, False, True, False, False]


def test_innovation_mean_and_variance_in_cm():
    stats = metrics.innovation_stats(np.array([[0.0, 0.01], [0.0, -0.03], [0.03, 0.04]]))
    assert stats.samples == 3
    assert stats.mean_cm == pytest.approx(3.0)  # |y| = 1, 3, 5 cm
    assert stats.variance_cm2 == pytest.approx(8.0 / 3.0)
    assert math.isnan(metrics.innovation_stats(np.empty((0, 2))).mean_cm)


def test_nis_of_a_consistent_filter_and_of_an_overconfident_one():
    rng = np.random.default_rng(0)
    good = metrics.nis_consistency(rng.chisquare(2, 20_000))
    assert good.consistent and good.mean == pytest.approx(2.0, abs=0.05)
    assert good.share_in_band == pytest.approx(0.95, abs=0.01)
    bad = metrics.nis_consistency([10.0] * 50)
    assert not bad.consistent and bad.mean == 10.0 and bad.share_in_band == 0.0
    lo, hi = bad.mean_band
    assert lo < 2.0 < hi
    timid = metrics.nis_consistency([0.01] * 50)  # R far too large: NIS far under chi2(2)
    assert not timid.consistent and timid.share_in_band == 0.0


def test_reacquisition_after_each_hidden_stretch():
    t = np.arange(40) / 10.0
    visible = np.ones(40)
    visible[:3] = 0.0  # not seen yet at the start: not an occlusion
    visible[10:15] = 0.0  # hidden 1.0 - 1.5 s
    visible[20:21] = 0.0  # one frame: under min_frames
    visible[30:34] = 0.0  # hidden 3.0 - 3.4 s, never tracked again
    tracking = np.ones(40, bool)
    tracking[10:18] = False  # tracked again at 1.8 s: 0.3 s after the ball reappeared
    tracking[30:] = False
    got = metrics.reacquisitions(t, visible, tracking)
    assert len(got) == 2
    assert (got[0].hidden_from_s, got[0].hidden_to_s) == (1.0, 1.5)
    assert got[0].reacquired_after_s == pytest.approx(0.3)
    assert got[1].hidden_from_s == 3.0 and got[1].reacquired_after_s is None


def test_angle_difference_wraps():
    d = metrics.angle_difference(np.array([math.pi - 0.1]), np.array([-math.pi + 0.1]))
    assert d[0] == pytest.approx(-0.2)


def test_hits_false_detections_and_misses_against_boxes():
    boxes = [
        [(10, 10, 20, 20)],  # hit
        [(10, 10, 20, 20)],  # detection outside: a false one and a miss
        [],  # no ball: the detection is false
        [(0, 0, 5, 5), (50, 50, 60, 60)],  # two balls, one found, one extra detection false
        [(10, 10, 20, 20)],  # nothing detected: a miss
    ]
    detections = [[(15, 15)], [(30, 30)], [(1, 1)], [(55, 52), (100, 100)], []]
    c = metrics.score_detections(detections, boxes)
    assert (c.images, c.with_ball, c.hits, c.false_detections, c.misses) == (5, 4, 2, 3, 2)
    assert c.hit_rate == 0.5 and c.false_per_image == pytest.approx(0.6)
    with pytest.raises(ValueError, match="2 detection lists for 1 images"):
        metrics.score_detections([[], []], [[]])


def test_follow_stats():
    s = metrics.follow_stats(
        clearance_m=[1.0, 0.6, 0.3, 0.8],
        collided=[False, False, True, False],
        visible=[0.0, 0.5, 1.0, 0.2],
        detected=[False, True, True, False],
        distance_m=[3.0, 1.5, 1.0, 1.4],
        following=[False, True, True, True],
        follow_distance_m=1.2,
    )
    assert (s.frames, s.min_clearance_m, s.collisions) == (4, 0.3, 1)
    assert s.in_view_share == 0.75 and s.detected_share == 0.5
    assert s.distance_error_mean_m == pytest.approx((0.3 - 0.2 + 0.2) / 3)
    assert s.distance_error_rms_m == pytest.approx(math.sqrt((0.09 + 0.04 + 0.04) / 3))
    with pytest.raises(ValueError, match="no frames"):
        metrics.follow_stats([], [], [], [], [], [], 1.2)
