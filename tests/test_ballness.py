"""The learned ball scorer: its patches, the shipped network through OpenCV's dnn, the default
ACD mode's choice and its "no ball", and the training's pure parts (split, count, calibrate)."""

from __future__ import annotations

import json
import shutil

import cv2
import numpy as np
import pytest
from tracklens.app.eval.ballness_data import Circle, ImageBlobs, LabelledFrame, label_candidate
from tracklens.app.eval.ballness_figures import Counts, count, format_curve
from tracklens.app.eval.ballness_train import calibrate, collect, split_groups
from tracklens.drivers.sim import render_still
from tracklens.pipelines.ball.acd import AcdConfig, Candidate, HueInterval, detect_colour
from tracklens.pipelines.ball.acd.ballness import (
    DEFAULT_MODEL,
    BallnessScorer,
    blob_confidence,
    default_scorer,
)
from tracklens.pipelines.ball.acd.patches import PATCH_CHANNELS, candidate_patch, relative_size
from tracklens.pipelines.ball.acd.sweep import small_threshold

FIELD = ("green", "white")


def _disk_image() -> np.ndarray:
    img = np.full((120, 160, 3), 200, np.uint8)
    cv2.circle(img, (80, 60), 20, (0, 0, 255), -1)
    return img


def test_a_patch_is_centred_on_the_circle_with_its_size_as_a_channel() -> None:
    patch = candidate_patch(_disk_image(), (80.0, 60.0), 20.5, 20, 1.6, FIELD)
    assert patch.shape == (5, 20, 20) and patch.dtype == np.float32
    red = patch[2] + 0.5  # BGR channel 2, back to 0..1
    assert red[10, 10] == pytest.approx(1.0, abs=0.02)  # the disk's centre is red
    assert red[0, 0] == pytest.approx(200 / 255, abs=0.02)  # the corner is the background
    # The disk fills about pi r^2 of the patch's (2 x 1.6 r)^2.
    assert (red > 0.9).mean() == pytest.approx(np.pi / (2 * 1.6) ** 2, abs=0.06)
    assert (patch[3] == relative_size(20.5, 120)).all()  # the size channel, constant
    bigger = candidate_patch(_disk_image(), (80.0, 60.0), 41.0, 20, 1.6, FIELD)
    assert bigger[3, 0, 0] > patch[3, 0, 0]


def test_the_background_channel_marks_the_field_round_the_ball_not_the_ball() -> None:
    img = np.zeros((120, 160, 3), np.uint8)
    img[:] = (40, 160, 30)  # the field's green (OpenCV H ~ 57)
    cv2.circle(img, (80, 60), 20, (0, 0, 255), -1)
    patch = candidate_patch(img, (80.0, 60.0), 20.5, 20, 1.6, FIELD)
    assert patch[4, 10, 10] == -0.5  # the red ball: not background
    assert patch[4, 0, 0] == 0.5  # the corner: the field
    # The same patch with no background colours named: nothing is background.
    none = candidate_patch(img, (80.0, 60.0), 20.5, 20, 1.6, ())
    assert (none[4] == -0.5).all()
    assert (none[:4] == patch[:4]).all()


def test_a_patch_off_the_image_repeats_the_border() -> None:
    patch = candidate_patch(_disk_image(), (0.0, 0.0), 10.0, 20, 1.6, FIELD)
    assert np.isfinite(patch).all()
    assert patch[2, 0, 0] == patch[2, 0, 1] == pytest.approx(200 / 255 - 0.5, abs=0.02)


def test_the_shipped_network_loads_with_its_metadata() -> None:
    meta = json.loads(DEFAULT_MODEL.with_suffix(".json").read_text())
    scorer = default_scorer()
    assert scorer.meta.patch_size == meta["patch_size"]
    assert scorer.meta.background == tuple(meta["background"]) == AcdConfig().background
    assert 0.0 < scorer.meta.threshold < 1.0
    assert scorer.meta.reacquire_threshold == meta["reacquire_threshold"]
    assert 0.0 < scorer.meta.reacquire_threshold <= scorer.meta.threshold
    assert DEFAULT_MODEL.stat().st_size < 10 * 2**20
    size = meta["patch_size"]
    p = scorer.confidences(np.zeros((3, PATCH_CHANNELS, size, size), np.float32))
    assert p.shape == (3,) and ((p >= 0) & (p <= 1)).all()
    assert len(scorer.confidences(np.zeros((0, PATCH_CHANNELS, size, size), np.float32))) == 0


def test_a_network_without_a_reacquire_threshold_restarts_at_its_threshold(tmp_path) -> None:
    """Weights trained before the reacquire threshold: a restart needs what a first start does."""
    shutil.copy(DEFAULT_MODEL, tmp_path / "old.onnx")
    meta = json.loads(DEFAULT_MODEL.with_suffix(".json").read_text())
    del meta["reacquire_threshold"]
    (tmp_path / "old.json").write_text(json.dumps({**meta, "threshold": 0.7}))
    loaded = BallnessScorer.load(tmp_path / "old.onnx").meta
    assert loaded.threshold == loaded.reacquire_threshold == 0.7


def test_a_network_without_a_small_ball_threshold_has_no_small_ball_pass(tmp_path) -> None:
    """Weights trained before the small-ball pass was calibrated: the pass is off, unless the
    config sets its threshold; the shipped network has one, and the config's wins over it."""
    shutil.copy(DEFAULT_MODEL, tmp_path / "old.onnx")
    meta = json.loads(DEFAULT_MODEL.with_suffix(".json").read_text())
    calibrated = meta.pop("small_threshold")
    (tmp_path / "old.json").write_text(json.dumps(meta))
    old = BallnessScorer.load(tmp_path / "old.onnx")
    shipped = BallnessScorer.load(DEFAULT_MODEL)
    assert old.meta.small_threshold is None
    assert small_threshold(AcdConfig(), old) is None
    assert small_threshold(AcdConfig(small_confidence=0.9), old) == 0.9
    assert small_threshold(AcdConfig(), shipped) == calibrated is not None
    assert small_threshold(AcdConfig(small_confidence=0.9), shipped) == 0.9
    assert small_threshold(AcdConfig(small_radius_px=0.0, small_confidence=0.9), shipped) is None


def test_a_broken_model_file_is_a_clear_error(tmp_path) -> None:
    bad = tmp_path / "x.onnx"
    bad.write_bytes(b"not onnx")
    with pytest.raises(ValueError, match=r"x\.onnx"):
        BallnessScorer.load(bad)


@pytest.mark.parametrize("hue", [0, 25, 90, 110, 150])  # not 60: the field's green
def test_the_default_mode_finds_a_rendered_ball_of_any_hue(hue: int) -> None:
    """A simulated ball on the field, of a hue the network never had as a label's colour."""
    still = render_still(3.0, 0.3, ball_hue=hue, seed=1)
    result = detect_colour(still.image, AcdConfig())
    assert result.chosen is not None, f"hue {hue}: no ball"
    u, v = result.chosen.centre
    assert np.hypot(u - still.truth.u, v - still.truth.v) <= still.truth.radius_px
    assert result.chosen.confidence >= default_scorer().meta.threshold
    assert result.threshold == default_scorer().meta.threshold
    assert result.interval is not None and result.interval.contains(hue)


def test_no_ball_is_an_answer() -> None:
    """The field with the ball behind the robot: candidates are scored, none reaches the
    threshold."""
    still = render_still(3.0, 180.0, ball_hue=0, seed=1)
    result = detect_colour(still.image, AcdConfig())
    assert result.chosen is None and result.interval is None
    assert all(c.confidence < result.threshold for c in result.candidates)


def test_blob_confidence_of_the_rendered_ball_beats_a_square() -> None:
    still = render_still(3.0, 0.3, ball_hue=0, seed=1)
    ball = detect_colour(still.image, AcdConfig()).chosen
    assert ball is not None
    scorer = default_scorer()
    p_ball, centre, _ = blob_confidence(scorer, still.image, ball.contour)
    assert np.hypot(*np.subtract(centre, ball.centre)) < 2.0
    img = still.image.copy()
    cv2.rectangle(img, (40, 300), (80, 340), (0, 0, 230), -1)
    square = np.array([[40, 300], [80, 300], [80, 340], [40, 340]], np.int32)
    p_square, _, _ = blob_confidence(scorer, img, square)
    assert p_ball > scorer.meta.threshold > p_square


def _candidate(u: float, v: float, r: float) -> Candidate:
    return Candidate(HueInterval(0, 19), np.zeros((4, 2), np.int32), (u, v), r, 1.0, 0.0, 0.0)


def test_candidate_labels_against_boxes_and_video_labels() -> None:
    boxed = LabelledFrame("a", "d", (Circle(50, 50, 10),), ((40, 40, 60, 60),))
    assert label_candidate(_candidate(50, 50, 10), boxed) == 1
    assert label_candidate(_candidate(50, 50, 2), boxed) is None  # a highlight inside the ball
    assert label_candidate(_candidate(62, 50, 10), boxed) is None  # just off the box
    assert label_candidate(_candidate(100, 50, 10), boxed) == 0
    video = LabelledFrame("v", "v#a", (Circle(50, 50, 10),), ())
    assert label_candidate(_candidate(53, 50, 11), video) == 1
    assert label_candidate(_candidate(60, 50, 10), video) is None
    assert label_candidate(_candidate(90, 50, 10), video) == 0
    assert label_candidate(_candidate(90, 50, 10), LabelledFrame("e", "d", (), ())) == 0


def _blobs(group: str, has_ball: bool, hit: list[bool]) -> ImageBlobs:
    n = len(hit)
    return ImageBlobs(
        "x",
        group,
        has_ball,
        np.zeros((n, 3, 2, 2), np.uint8),
        np.zeros(n),
        np.zeros(n),
        np.array(hit),
    )


def test_groups_split_into_balanced_folds_that_never_share_a_day() -> None:
    images = [
        _blobs(g, True, [True])
        for g, n in (("a", 6), ("b", 3), ("c", 3), ("d", 2))
        for _ in range(n)
    ]
    folds = split_groups(images, 2, seed=0)
    assert sorted(map(sorted, folds)) == [["a"], ["b", "c", "d"]] or set().union(*folds) == set(
        "abcd"
    )
    assert all(not (f & g) for i, f in enumerate(folds) for g in folds[i + 1 :])
    sizes = [sum(1 for im in images if im.group in f) for f in folds]
    assert max(sizes) - min(sizes) <= 2


def test_count_and_calibrate() -> None:
    images = [
        _blobs("d", True, [True, False]),  # the ball is blob 0
        _blobs("d", True, [False, True]),
        _blobs("d", False, [False]),
    ]
    confidences = [np.array([0.9, 0.2]), np.array([0.7, 0.3]), np.array([0.6])]
    assert count(images, confidences, 0.5) == Counts(
        2, hits=1, without_ball=1, false=1, ranked_first=1
    )
    assert count(images, confidences, 0.95) == Counts(
        2, hits=0, without_ball=1, false=0, ranked_first=1
    )
    t = calibrate(images, confidences)
    # Above the ball-less image's 0.6, at or below the first ball's 0.9: one hit, no false.
    assert 0.6 < t <= 0.9
    assert count(images, confidences, t) == Counts(2, 1, 1, 0, 1)


def test_the_threshold_curve_counts_robocup_days_only() -> None:
    images = [
        _blobs("20240101", True, [True, False]),
        _blobs("20240101", False, [False]),
        _blobs("ball2#a", False, [False]),  # a video's frame: not a RoboCup day
    ]
    confidences = [np.array([0.92, 0.1]), np.array([0.75]), np.array([0.99])]
    threshold, hits, false = (
        line.split() for line in format_curve(images, confidences).splitlines()
    )
    assert threshold[0] == "threshold" and hits[0] == "hits/1" and false[0] == "false/1"
    at = dict(zip(threshold[1:], zip(hits[1:], false[1:], strict=True), strict=True))
    assert at["0.7"] == ("1", "1") and at["0.8"] == ("1", "0") and at["0.93"] == ("0", "0")


def test_a_truncated_blob_cache_is_collected_again(tmp_path, capsys) -> None:
    """A training run stopped while writing its cache: the next run says so and collects
    again, and the cache it writes is whole."""
    still = render_still(3.0, 0.3, ball_hue=0, seed=1)
    day = tmp_path / "data" / "robocup_ml" / "20230101"
    day.mkdir(parents=True)
    cv2.imwrite(str(day / "a.png"), still.image)
    h, w = still.image.shape[:2]
    r, u, v = still.truth.radius_px, still.truth.u, still.truth.v
    (day / "a.txt").write_text(f"0 {u / w} {v / h} {2 * r / w} {2 * r / h}\n")
    cache = tmp_path / "blobs.npz"
    cache.write_bytes(b"PK\x03\x04 and then nothing")
    images = collect(tmp_path / "data", cache)
    assert "unreadable" in capsys.readouterr().out
    assert [(i.group, i.has_ball) for i in images] == [("20230101", True)]
    again = collect(tmp_path / "data", cache)
    assert "unreadable" not in capsys.readouterr().out
    assert np.array_equal(again[0].labels, images[0].labels)
    assert list(tmp_path.glob("*.partial")) == []
