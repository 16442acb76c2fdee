"""Why nothing tracks: a detection refused as a track start is a typed StartRefused with the
numbers, an event once per streak, and a count by reason in the run's health summary."""

from __future__ import annotations

from dataclasses import replace

import pytest
from tracklens.app.health import Health
from tracklens.app.outputs.tracks_csv import COLUMNS, row
from tracklens.app.runs.ball import BallRun
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.sim import DEFAULT_CAMERA
from tracklens.pipelines.ball import pipeline as pipeline_module
from tracklens.pipelines.ball import scored_odm
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.result import RefusalReason, StartRefused, TrackState
from tracklens.pipelines.ball.start_gate import RefusalStreaks

from tests.scenes import LEVEL_CAMERA, WALL_CONFIG, ball_on_wall

R = 0.11
PITCHED = pinhole_from_sim(DEFAULT_CAMERA)
LEVEL = pinhole_from_sim(LEVEL_CAMERA)
FRAME_NS = 33_333_333

SMALL = (DEFAULT_CAMERA, (2.0, 0.0, 0.04), 0.04)  # a 4 cm ball on the ground, 11 cm expected
CLIPPED = (DEFAULT_CAMERA, (1.2, 1.35, R), R)  # half out of the left of the image
FAR_ABOVE = (LEVEL_CAMERA, (14.0, 0.0, 1.6), R)  # above the horizon, 2.5 px: no range at all


def _frames(scene, n: int, seed0: int = 0) -> list:
    camera, centre, radius = scene
    return [ball_on_wall(camera, centre, radius, hue=110, seed=seed0 + k)[0] for k in range(n)]


def _run(pipeline: BallPipeline, frames: list, first: int = 0) -> list:
    return [pipeline.on_frame((first + k) * FRAME_NS, image) for k, image in enumerate(frames)]


def _refusal_events(results) -> list[str]:
    return [e for r in results for e in r.events if e.startswith("track start refused")]


def test_a_ball_smaller_than_the_geometry_allows_is_refused_once_per_streak() -> None:
    results = _run(BallPipeline(WALL_CONFIG, PITCHED), _frames(SMALL, 6))
    assert all(r.state is TrackState.SEARCHING for r in results)
    refusals = [r.refusal for r in results]
    assert all(f is not None and f.reason is RefusalReason.SIZE for f in refusals)
    assert [f.streak for f in refusals] == [1, 2, 3, 4, 5, 6]
    first = refusals[0]
    assert first.expected_px > 2.0 * first.radius_px  # the numbers say why
    (event,) = _refusal_events(results)
    assert event.startswith("track start refused: size against the geometry (radius ")
    assert f"expected {first.expected_px:.1f} px" in event


def test_a_new_reason_is_a_new_streak() -> None:
    pipeline = BallPipeline(WALL_CONFIG, PITCHED)
    results = _run(pipeline, _frames(SMALL, 3))
    results += _run(pipeline, _frames(CLIPPED, 3), first=3)
    results += _run(pipeline, _frames(SMALL, 2), first=6)
    reasons = [r.refusal.reason for r in results]
    assert (
        reasons == [RefusalReason.SIZE] * 3 + [RefusalReason.CLIPPED] * 3 + [RefusalReason.SIZE] * 2
    )
    events = _refusal_events(results)
    assert len(events) == 3 and "cut by the image border" in events[1]
    assert [r.clipped for r in results] == [False] * 3 + [True] * 3 + [False] * 2


def test_no_ground_point_and_no_usable_radius() -> None:
    """A level camera, a far ball above the horizon: too few pixels to range by its size."""
    results = _run(BallPipeline(WALL_CONFIG, LEVEL), _frames(FAR_ABOVE, 3))
    refusal = results[-1].refusal
    assert refusal is not None and refusal.reason is RefusalReason.NO_RANGE
    assert refusal.expected_px is None and refusal.range_m is None
    assert results[-1].odm.detection.radius_px < WALL_CONFIG.radius_range_min_px


def test_a_track_start_resets_the_streak() -> None:
    pipeline = BallPipeline(WALL_CONFIG, PITCHED)
    _run(pipeline, _frames(SMALL, 2))
    whole = _run(pipeline, _frames((DEFAULT_CAMERA, (2.0, 0.0, R), R), 2), first=2)
    assert whole[0].refusal is None and whole[0].state is TrackState.TRACKING
    assert whole[0].events[-1] == "ball acquired, range from fused"


@pytest.mark.parametrize(("confidence", "starts"), [(None, True), (0.9, True), (0.2, False)])
def test_a_scored_detection_needs_the_confidence(monkeypatch, confidence, starts) -> None:
    """The scorer's confidence (Detection.confidence) gates a start; unscored is not held to it."""
    detect = scored_odm.detect_ball

    def scored(*args, **kwargs):
        result = detect(*args, **kwargs)
        det = replace(result.detection, confidence=confidence)
        return replace(result, detection=det)

    monkeypatch.setattr(scored_odm, "detect_ball", scored)
    frames = _frames((DEFAULT_CAMERA, (2.0, 0.0, R), R), 2)
    results = _run(BallPipeline(WALL_CONFIG, PITCHED), frames)
    assert (results[-1].state is TrackState.TRACKING) is starts
    if not starts:
        refusal = results[-1].refusal
        assert refusal.reason is RefusalReason.CONFIDENCE and refusal.confidence == 0.2
        assert "confidence 0.20 < 0.50" in _refusal_events(results)[0]


def test_the_health_summary_counts_refusals_by_reason() -> None:
    health = Health()
    run = BallRun(BallPipeline(WALL_CONFIG, PITCHED), "test", health=health)
    frames = _frames(SMALL, 4) + _frames(CLIPPED, 2) + _frames(SMALL, 3)
    for k, image in enumerate(frames):
        run.handle(CameraFrame(k * FRAME_NS, "ball", image))
    run.finish()
    assert health.lines() == [
        "2 x track start refused: cut by the image border (in 1 streaks)",
        "7 x track start refused: size against the geometry (in 2 streaks)",
    ]
    assert sum("track start refused" in e for e in run.summary.events) == 3


def test_a_detection_on_the_blob_its_search_chose_takes_the_search_s_confidence(
    monkeypatch,
) -> None:
    """ODM's one hue interval may score the ball under the threshold where the search's window
    scored it over: on the frame of the search, a detection on the chosen blob may start."""
    detect = scored_odm.detect_ball

    def low(*args, **kwargs):
        result = detect(*args, **kwargs)
        return replace(result, detection=replace(result.detection, confidence=0.2))

    monkeypatch.setattr(scored_odm, "detect_ball", low)
    (image,) = _frames((DEFAULT_CAMERA, (2.0, 0.0, R), R), 1)
    for vouch, starts in ((0.9, True), (0.3, False)):
        pipeline = BallPipeline(WALL_CONFIG, PITCHED, search_elsewhere=True)
        acd = pipeline.colour_search(image)
        assert acd.chosen is not None
        acd = replace(acd, chosen=replace(acd.chosen, confidence=vouch))
        result = pipeline.on_frame(0, image, pipeline_module.SearchedColour(0, acd))
        assert (result.state is TrackState.TRACKING) is starts
        if starts:
            assert result.odm is not None and result.odm.detection is not None
            assert result.odm.detection.confidence == 0.9
        else:  # under the threshold either way: refused with the better of the two
            assert result.refusal is not None and result.refusal.confidence == 0.3


def _scored_at(monkeypatch, confidence: list[float]) -> None:
    """Every scored blob gets `confidence[0]` (a list, so the test may change it midway)."""
    score = scored_odm.blob_confidence

    def fixed(scorer, image, contour):
        _, centre, radius = score(scorer, image, contour)
        return confidence[0], centre, radius

    monkeypatch.setattr(scored_odm, "blob_confidence", fixed)


def _scored_pipeline(search_elsewhere: bool = False) -> BallPipeline:
    """The wall scene's pipeline with the ball's colour known and a scorer whose first-start
    threshold is 0.9 and reacquire threshold 0.6."""
    (image,) = _frames((DEFAULT_CAMERA, (2.0, 0.0, R), R), 1)
    hue = BallPipeline(WALL_CONFIG, PITCHED).on_frame(0, image).hue
    acd = replace(WALL_CONFIG.acd, mode="default")
    config = replace(WALL_CONFIG, acd=acd, known_hue=hue)
    pipeline = BallPipeline(config, PITCHED, search_elsewhere=search_elsewhere)
    assert pipeline.scorer is not None
    meta = pipeline.scorer.meta
    pipeline.scorer.meta = replace(meta, threshold=0.9, reacquire_threshold=0.6)
    return pipeline


def test_a_lost_track_restarts_at_the_reacquire_threshold(monkeypatch) -> None:
    """A ball scored between the two thresholds may restart a lost track on its colour, but not
    begin the first track."""
    confidence = [0.95]
    _scored_at(monkeypatch, confidence)
    ball = _frames((DEFAULT_CAMERA, (2.0, 0.0, R), R), 1)[0]
    gone = _frames((DEFAULT_CAMERA, (-2.0, 0.0, R), R), 1)[0]  # behind the camera: a bare wall

    pipeline = _scored_pipeline()
    assert pipeline.on_frame(0, ball).state is TrackState.TRACKING
    seen = _run(pipeline, [gone] * (WALL_CONFIG.max_missed_frames + 1), first=1)
    assert seen[-1].state is TrackState.LOST and pipeline.reacquiring
    confidence[0] = 0.75
    back = pipeline.on_frame(40 * FRAME_NS, ball)
    assert back.state is TrackState.TRACKING
    assert back.events[-1].startswith("ball reacquired")

    first = _scored_pipeline().on_frame(0, ball)
    assert first.state is TrackState.SEARCHING
    assert first.refusal is not None and first.refusal.reason is RefusalReason.CONFIDENCE
    assert first.refusal.threshold == 0.9
    # not a ball: neither a detection nor a measurement of one (a range of it was kept)
    assert first.odm is not None and first.odm.detection is None
    assert first.measurement is None and first.range_source is None
    cells = dict(zip(COLUMNS, row(first), strict=True))
    assert (cells["detected"], cells["x_m"], cells["range_source"]) == ("0", "", "")
    assert cells["start_refused"] == "confidence below threshold"
    assert cells["confidence"] == "0.750"  # the refused one's, which the row would not show


@pytest.mark.parametrize(("confidence", "restarts"), [(0.75, True), (0.5, False)])
def test_a_lost_track_is_looked_for_in_its_own_colour(monkeypatch, confidence, restarts) -> None:
    """A search may put another colour in use while the track is lost (a hand's, while the ball
    is held): the ball is still found in the lost track's colour, at the reacquire threshold."""
    scored = [0.95]
    _scored_at(monkeypatch, scored)
    ball = _frames((DEFAULT_CAMERA, (2.0, 0.0, R), R), 1)[0]
    gone = _frames((DEFAULT_CAMERA, (-2.0, 0.0, R), R), 1)[0]
    pipeline = _scored_pipeline()
    pipeline.on_frame(0, ball)
    _run(pipeline, [gone] * (WALL_CONFIG.max_missed_frames + 1), first=1)
    lost = pipeline.hue
    pipeline.hue = replace(lost, lo=(lost.lo + 90) % 180, hi=(lost.hi + 90) % 180)
    scored[0] = confidence
    back = pipeline.on_frame(40 * FRAME_NS, ball)
    assert (back.state is TrackState.TRACKING) is restarts
    assert (pipeline.hue == lost) is restarts
    if restarts:
        assert len(back.events) == 2
        assert back.events[0] == f"colour back to hue {lost}, the lost track's"
        assert back.events[1].startswith("ball reacquired")
        assert back.odm is not None and back.odm.detection is not None
    else:  # the colour in use saw nothing: the refusal said is the lost colour's
        assert back.refusal is not None and back.refusal.reason is RefusalReason.CONFIDENCE
        assert back.refusal.threshold == 0.6 and back.refusal.confidence == 0.5
        assert _refusal_events([back]) == [back.refusal.text()]


def test_a_search_of_another_colour_does_not_vouch_in_the_lost_one(monkeypatch) -> None:
    """While lost, a search adopting another colour (its confident winner covering the ball, as
    a hand holding it would) lends its confidence to nothing of the lost colour: a ball scored
    under the reacquire threshold there does not restart the track."""
    scored = [0.95]
    _scored_at(monkeypatch, scored)
    ball = _frames((DEFAULT_CAMERA, (2.0, 0.0, R), R), 1)[0]
    gone = _frames((DEFAULT_CAMERA, (-2.0, 0.0, R), R), 1)[0]
    pipeline = _scored_pipeline(search_elsewhere=True)
    pipeline.on_frame(0, ball)
    _run(pipeline, [gone] * (WALL_CONFIG.max_missed_frames + 1), first=1)
    lost = pipeline.hue
    acd = BallPipeline(WALL_CONFIG, PITCHED).colour_search(ball)
    assert acd.chosen is not None
    other = replace(lost, lo=(lost.lo + 90) % 180, hi=(lost.hi + 90) % 180)
    acd = replace(acd, refined=other, chosen=replace(acd.chosen, confidence=0.99))
    scored[0] = 0.5
    frame = WALL_CONFIG.max_missed_frames + 2
    result = pipeline.on_frame(40 * FRAME_NS, ball, pipeline_module.SearchedColour(frame, acd))
    assert result.hue == other, "the search's colour was adopted"
    assert result.state is TrackState.LOST and pipeline.hue == other


def test_refusals_count_in_streaks_of_one_reason() -> None:
    """A streak goes on while its reason recurs within the gap; another reason, a longer gap
    or a started track begins a new one."""
    streaks = RefusalStreaks(gap=3)
    size, confidence = RefusalReason.SIZE, RefusalReason.CONFIDENCE
    assert [streaks.counted(size, f) for f in (0, 1, 4)] == [1, 2, 3]
    assert streaks.counted(size, 8) == 1  # 4 frames after the last: a new streak
    assert streaks.counted(confidence, 9) == 1
    assert streaks.counted(confidence, 10) == 2
    streaks.end()
    assert streaks.counted(confidence, 11) == 1


def test_a_confident_detection_refused_for_another_reason_says_so() -> None:
    """A ball cut by the border is refused however confident: the text does not claim its
    confidence fell short."""
    cut = StartRefused(
        reason=RefusalReason.CLIPPED,
        radius_px=38.0,
        expected_px=None,
        range_m=None,
        confidence=0.93,
        threshold=0.84,
        streak=1,
    )
    assert "confidence 0.93 >= 0.84" in cut.text()
    low = replace(cut, reason=RefusalReason.CONFIDENCE, confidence=0.2)
    assert "confidence 0.20 < 0.84" in low.text()
