"""A coasting track whose window holds only a speck of the ball's hue looks over the whole frame,
and takes the most ball-like of its best blobs by shape (`ScoredOdm._whole_frame`).

The ball is a real one: ball2.mp4's (MIT, Florian Trautweiler) frame 290, its labelled disc
pasted on a white wall, so that the shipped network scores it as it scores that video."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.app.config import load_pipeline_config, load_world
from tracklens.app.eval.ballness_data import read_video_labels
from tracklens.app.outputs.tracks_csv import COLUMNS, row
from tracklens.pipelines.ball import scored_odm
from tracklens.pipelines.ball.acd import Candidate, HueInterval
from tracklens.pipelines.ball.acd.ballness import scorer_for
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.odm import OdmConfig, ball_candidates, detect_ball
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.result import TrackState
from tracklens.pipelines.ball.scored_odm import Expected, ScoredOdm

ROOT = Path(__file__).resolve().parents[1]
WALL = 225  # grey level of the white wall
FIRST_SEEN, AWAY = (200, 240), (520, 240)  # where the ball is, then where it comes back


@pytest.fixture(scope="module")
def ball_disc(shared_data) -> tuple[np.ndarray, np.ndarray]:
    """ball2's frame 290 cut round its label: the square patch and the disc's pixels in it."""
    video = shared_data("ball_videos/ball2.mp4")
    ball = read_video_labels(shared_data("ball_videos/ball2.labels.csv"))[290]
    assert ball is not None
    cap = cv2.VideoCapture(str(video))
    try:
        cap.set(cv2.CAP_PROP_POS_FRAMES, 290)
        ok, frame = cap.read()
    finally:
        cap.release()
    assert ok
    r = math.ceil(ball.r * 1.3)
    u, v = round(ball.u), round(ball.v)
    patch = frame[v - r : v + r + 1, u - r : u + r + 1].copy()
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return patch, xx**2 + yy**2 <= (ball.r * 1.05) ** 2


def _wall(
    disc: tuple[np.ndarray, np.ndarray],
    ball_at: tuple[int, int] | None = None,
    speck_at: tuple[int, int] | None = None,
) -> np.ndarray:
    """A 640x480 white wall, the ball pasted at `ball_at`, a dot of its colour at `speck_at`."""
    patch, inside = disc
    image = np.full((480, 640, 3), WALL, np.uint8)
    if ball_at is not None:
        r = patch.shape[0] // 2
        u, v = ball_at
        image[v - r : v + r + 1, u - r : u + r + 1][inside] = patch[inside]
    if speck_at is not None:
        colour = tuple(int(c) for c in np.median(patch[inside], axis=0))
        cv2.circle(image, speck_at, 4, colour, -1)
    return image


def _last_detection(ball_disc, whole_frame_rescue: bool, after: int = 1):
    """Ten frames of the ball, three of none (the track coasts), then `after` frames of a speck
    where the track expects the ball and the ball far from it: the first of those frames'
    state and detection, and the events of all of them."""
    world = load_world(ROOT / "configs" / "ball2.toml")
    config = replace(load_pipeline_config(None, world), whole_frame_rescue=whole_frame_rescue)
    pipeline = BallPipeline(config, world.camera)
    frames = [_wall(ball_disc, FIRST_SEEN)] * 10 + [_wall(ball_disc)] * 3
    frames += [_wall(ball_disc, AWAY, speck_at=FIRST_SEEN)] * after
    events: list[str] = []
    first = None
    for k, frame in enumerate(frames):
        result = pipeline.on_frame(k * 33_333_333, frame)
        if k == 9:
            assert result.state is TrackState.TRACKING
        if k >= 13:
            events += result.events
            first = first or result
    assert first is not None and first.odm is not None
    cells = dict(zip(COLUMNS, row(first), strict=True))  # what `--tracks-out` writes of it
    passed_over = first.odm.passed_over
    assert cells["passed_over"] == ("" if passed_over is None else f"{passed_over:.3f}")
    assert cells["confidence"] != "" or first.odm.detection is None
    return first.state, first.odm.detection, events


def test_a_coasting_track_finds_the_ball_away_from_its_window(ball_disc) -> None:
    state, det, events = _last_detection(ball_disc, whole_frame_rescue=True, after=2)
    assert det is not None and det.confidence is not None
    told = [e for e in events if e.startswith("ODM's blob no ball (P(ball) 0.2")]
    assert len(told) == 1, events  # once for the streak of two frames
    assert state is TrackState.COASTING  # three frames of nothing, and a far jump
    assert det is not None and det.confidence is not None and det.confidence >= 0.5
    assert math.hypot(det.u - AWAY[0], det.v - AWAY[1]) < 20.0  # the ball's radius: 33 px
    assert det.radius_px > 20.0


def test_without_the_rescue_the_window_keeps_its_speck(ball_disc) -> None:
    _, det, events = _last_detection(ball_disc, whole_frame_rescue=False)
    assert not any(e.startswith("ODM's blob no ball") for e in events)
    assert det is not None and math.hypot(det.u - FIRST_SEEN[0], det.v - FIRST_SEEN[1]) < 2.0
    assert det.confidence is not None and det.confidence < 0.5


def test_candidates_come_best_fit_first() -> None:
    """`ball_candidates` ranks as ODM's own choice does: its first is `detect_ball`'s blob."""
    image = np.full((240, 320, 3), WALL, np.uint8)
    green = (40, 180, 40)  # BGR: hue 60, saturated
    cv2.circle(image, (80, 120), 25, green, -1)  # a disc: the best fit
    cv2.rectangle(image, (180, 60), (300, 90), green, -1)  # a bar: round it is not
    cv2.circle(image, (250, 180), 6, green, -1)  # a small dot: little evidence
    config = OdmConfig()
    hue = HueInterval(50, 70)
    mask, found = ball_candidates(image, hue, config, background=(), count=2)
    assert len(found) == 2
    assert math.hypot(found[0].u - 80, found[0].v - 120) < 1.0
    only = detect_ball(image, hue, config, background=()).detection
    assert only is not None and (only.u, only.v) == (found[0].u, found[0].v)
    assert mask.shape == (240, 320) and mask.max() == 1
    assert len(ball_candidates(image, hue, config, background=(), count=5)[1]) == 3


def test_of_equal_blobs_the_candidates_begin_with_odms_own() -> None:
    image = np.full((240, 320, 3), WALL, np.uint8)
    for u in (80, 240):  # two identical discs: equal fits
        cv2.circle(image, (u, 120), 20, (40, 180, 40), -1)
    hue = HueInterval(50, 70)
    _, found = ball_candidates(image, hue, OdmConfig(), background=(), count=2)
    only = detect_ball(image, hue, OdmConfig(), background=()).detection
    assert only is not None and len(found) == 2 and (found[0].u, found[0].v) == (only.u, only.v)


# ScoredOdm's rescue, its conditions one by one: a green wall scene with a speck of the ball's
# colour where the track expects the ball and the ball itself far off, the network's verdict
# fixed by blob size (a blob over 10 px in radius scores BALL_P, a smaller one SPECK_P).
SPECK_AT, BALL_AT = (100, 100), (500, 300)
SPECK_P, BALL_P = 0.1, 0.9
RED = HueInterval(170, 9)


def _scene() -> np.ndarray:
    image = np.full((480, 640, 3), (40, 140, 40), np.uint8)
    cv2.circle(image, SPECK_AT, 4, (0, 0, 220), -1)
    cv2.circle(image, BALL_AT, 25, (0, 0, 220), -1)
    return image


@pytest.fixture
def fixed_scores(monkeypatch) -> None:
    def by_size(scorer, image, contour):
        (u, v), r = cv2.minEnclosingCircle(contour.reshape(-1, 1, 2).astype(np.float32))
        return (BALL_P if r > 10 else SPECK_P), (u, v), r + 0.5

    monkeypatch.setattr(scored_odm, "blob_confidence", by_size)


def _odm(**changes) -> ScoredOdm:
    config = replace(BallPipelineConfig(), **changes)
    return ScoredOdm(config, scorer_for(config.acd.model))


def _centre(odm: ScoredOdm, expected: Expected, **kw) -> tuple[float, float]:
    det = odm.detect(_scene(), RED, None, expected, **kw).detection
    assert det is not None
    return det.u, det.v


COASTING = Expected(centre_px=(100.0, 100.0), radius_px=5.0, coasting=True)


def _near(centre: tuple[float, float], at: tuple[int, int]) -> bool:
    return math.hypot(centre[0] - at[0], centre[1] - at[1]) < 3.0


@pytest.mark.usefixtures("fixed_scores")
def test_a_coasting_tracks_speck_gives_way_to_the_ball() -> None:
    odm = _odm().detect(_scene(), RED, None, COASTING)
    assert odm.detection is not None and _near((odm.detection.u, odm.detection.v), BALL_AT)
    assert odm.passed_over == SPECK_P  # the viewer's event names what was passed over


@pytest.mark.usefixtures("fixed_scores")
def test_no_rescue_while_the_track_has_its_measurements() -> None:
    tracking = replace(COASTING, coasting=False)
    assert _near(_centre(_odm(), tracking), SPECK_AT)


@pytest.mark.usefixtures("fixed_scores")
def test_no_rescue_when_it_is_turned_off_or_for_the_literal_odm() -> None:
    assert _near(_centre(_odm(whole_frame_rescue=False), COASTING), SPECK_AT)
    literal = _odm(odm=OdmConfig(mode="literal"))
    det = literal.detect(_scene(), RED, None, COASTING).detection
    assert det is not None and det.radius_px < 10.0  # the window's pixels, as the paper has it


def test_no_rescue_for_a_credible_blob_or_to_a_blob_no_ball(monkeypatch) -> None:
    for speck, ball in ((0.6, 0.9), (0.1, 0.4)):

        def by_size(scorer, image, contour, speck=speck, ball=ball):
            (u, v), r = cv2.minEnclosingCircle(contour.reshape(-1, 1, 2).astype(np.float32))
            return (ball if r > 10 else speck), (u, v), r + 0.5

        monkeypatch.setattr(scored_odm, "blob_confidence", by_size)
        assert _near(_centre(_odm(), COASTING), SPECK_AT), (speck, ball)


@pytest.mark.usefixtures("fixed_scores")
def test_a_blob_the_search_chose_on_this_frame_is_not_rescued() -> None:
    """The search's confidence vouches for the window's blob first: then it is no speck."""
    chosen = Candidate(
        interval=RED,
        contour=np.zeros((0, 2), np.int32),
        centre=(float(SPECK_AT[0]), float(SPECK_AT[1])),
        radius=5.0,
        area=50.0,
        relative_error=0.0,
        score=0.5,
        confidence=0.95,
    )
    centre = _centre(_odm(), COASTING, chosen=chosen)
    assert _near(centre, SPECK_AT)


def test_with_no_track_a_crisp_speck_gives_way_to_a_ball_unlike_a_disc(monkeypatch) -> None:
    """No track (a lost ball searched for): ODM's whole-frame choice by shape is the crisp
    speck; the blob the network rates a ball (here an ellipse, which shape ranks below it)
    is taken instead."""
    image = np.full((480, 640, 3), (40, 140, 40), np.uint8)
    cv2.circle(image, SPECK_AT, 4, (0, 0, 220), -1)
    cv2.ellipse(image, BALL_AT, (40, 16), 0.0, 0.0, 360.0, (0, 0, 220), -1)
    by_shape = detect_ball(image, RED, OdmConfig(), background=()).detection
    assert by_shape is not None and _near((by_shape.u, by_shape.v), SPECK_AT)

    def by_size(scorer, image, contour):
        (u, v), r = cv2.minEnclosingCircle(contour.reshape(-1, 1, 2).astype(np.float32))
        return (BALL_P if r > 10 else SPECK_P), (u, v), r + 0.5

    monkeypatch.setattr(scored_odm, "blob_confidence", by_size)
    det = _odm().detect(image, RED, None, Expected()).detection
    assert det is not None and _near((det.u, det.v), BALL_AT) and det.confidence == BALL_P
