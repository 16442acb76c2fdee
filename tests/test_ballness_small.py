"""The small-ball pass bench's counting and calibration (`bench.small_ball_pass`)."""

from __future__ import annotations

from bench.small_ball_pass import Choice, calibrated, counts

CHOICES = [
    Choice(has_ball=True, first=0.97, first_hit=True, small=0.999, small_hit=False),  # found
    Choice(has_ball=True, first=0.50, first_hit=False, small=0.995, small_hit=True),  # far
    Choice(has_ball=True, first=0.95, first_hit=False, small=0.999, small_hit=True),  # confuser
    Choice(has_ball=False, first=0.20, first_hit=False, small=0.97, small_hit=False),
    Choice(has_ball=False, first=0.10, first_hit=False, small=0.0, small_hit=False),
]


def test_the_pass_runs_only_where_the_sweep_says_no_ball() -> None:
    """At 0.93 the sweep hits the first ball and takes a confuser on the third; the pass, at
    0.99, adds the far ball and never replaces a choice the sweep made."""
    assert counts(CHOICES, 0.93, 2.0) == (1, 3, 0, 2)
    assert counts(CHOICES, 0.93, 0.99) == (2, 3, 0, 2)
    assert counts(CHOICES, 0.93, 0.95) == (2, 3, 1, 2)  # a ball-less image's small blob taken


def test_the_pass_threshold_is_the_highest_of_the_best_gain() -> None:
    """Any threshold in (0.97, 0.995] gains the far ball without a false detection: the
    highest of them, 0.99, is chosen; with no image that gains, no pass (2.0)."""
    assert calibrated(CHOICES, 0.93) == 0.99
    assert calibrated(CHOICES[:1] + CHOICES[3:], 0.93) == 2.0
    assert calibrated([], 0.93) == 2.0
