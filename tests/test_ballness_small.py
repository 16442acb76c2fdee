"""The small-ball pass's counting and calibration (`app.eval.ballness_small`)."""

from __future__ import annotations

from tracklens.app.eval.ballness_figures import small_pass_report
from tracklens.app.eval.ballness_small import NO_PASS, Choice, PassCounts, calibrated, counts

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
    assert counts(CHOICES, 0.93, NO_PASS) == PassCounts(1, 3, 0, 2)
    assert counts(CHOICES, 0.93, 0.99) == PassCounts(2, 3, 0, 2)
    assert counts(CHOICES, 0.93, 0.95) == PassCounts(2, 3, 1, 2)  # a ball-less image's blob


def test_the_pass_threshold_is_the_highest_of_the_best_gain() -> None:
    """Any threshold in (0.97, 0.995] gains the far ball without a false detection: the
    highest of them, 0.99, is chosen; with no image that gains, no pass."""
    assert calibrated(CHOICES, 0.93, 2.0) == 0.99
    assert calibrated(CHOICES[:1] + CHOICES[3:], 0.93, 2.0) == NO_PASS
    assert calibrated([], 0.93, 2.0) == NO_PASS


def test_a_false_detection_outweighs_a_ball_by_the_false_weight() -> None:
    """One far ball at 0.995 and one ball-less image's blob at 0.999: with as many images with
    a ball as without, the ball is worth the false detection at a weight under 1, not at 2."""
    choices = [
        Choice(has_ball=True, first=0.5, first_hit=False, small=0.995, small_hit=True),
        Choice(has_ball=False, first=0.1, first_hit=False, small=0.999, small_hit=False),
    ]
    assert calibrated(choices, 0.93, 2.0) == NO_PASS
    assert calibrated(choices, 0.93, 0.5) == 0.99


def test_the_training_report_gives_the_pass_threshold_and_both_figures() -> None:
    """`tracklens train` writes the calibrated threshold beside the figures without and with
    the pass; where the pass gains nothing it says so (None) and both figures are the same."""
    report = small_pass_report(CHOICES, 0.93, calibrated(CHOICES, 0.93, 2.0))
    assert report == {
        "small_threshold": 0.99,
        "without": {"hits": 1, "with_ball": 3, "false": 0, "without_ball": 2},
        "with": {"hits": 2, "with_ball": 3, "false": 0, "without_ball": 2},
    }
    none = small_pass_report(CHOICES[3:], 0.93, calibrated(CHOICES[3:], 0.93, 2.0))
    assert none["small_threshold"] is None and none["without"] == none["with"]
