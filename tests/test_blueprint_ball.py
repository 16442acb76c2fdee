"""The ball tracker's Rerun views: geometry helpers, and what a recorded .rrd holds per frame."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader
from tracklens.app.outputs.rerun_sink import RerunSink, open_recording
from tracklens.blueprints import ball
from tracklens.blueprints.archetypes import RUN_EVENTS
from tracklens.blueprints.ball.frame import range_label
from tracklens.blueprints.common import (
    CHI2_2_LOWER_95,
    CHI2_2_UPPER_95,
    circle_polygon,
    closed,
    covariance_ellipse,
    ellipse_axes,
    hue_rgb,
    topdown,
)
from tracklens.pipelines.ball.acd import AcdResult, Candidate, HueInterval
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.odm import Detection, OdmResult
from tracklens.pipelines.ball.ranging import RangeSource
from tracklens.pipelines.ball.result import (
    BallFrameResult,
    Innovation,
    RefusalReason,
    StartRefused,
    TrackEstimate,
    TrackState,
)

from tests.rrd import Recording

W, H = 320, 240
CAMERA = PinholeCamera(W, H, 260.0, 260.0, 160.0, 120.0, 0.8, 40.0)

# ---------------------------------------------------------------------------------------------
# Geometry helpers


def test_topdown_puts_forward_up_and_left_left():
    # Spatial2DView: x right, y down. Forward (+x robot) is up (-y screen); left (+y) is left (-x).
    np.testing.assert_allclose(topdown(np.array([1.0, 0.0])), [0.0, -1.0])
    np.testing.assert_allclose(topdown(np.array([0.0, 1.0])), [-1.0, 0.0])
    np.testing.assert_allclose(topdown(np.array([[2.0, -0.5]])), [[0.5, -2.0]])


def test_two_sigma_polygon_of_a_diagonal_covariance_has_the_right_semi_axes():
    cov = np.diag([0.09, 0.01])  # sigma 0.3 along x, 0.1 along y
    mean = np.array([2.0, -1.0])
    poly = covariance_ellipse(mean, cov, n_sigma=2.0, n=64)
    assert poly.shape == (65, 2)
    np.testing.assert_allclose(poly[0], poly[-1])  # closed
    d = poly - mean
    assert np.max(np.abs(d[:, 0])) == pytest.approx(0.6)
    assert np.max(np.abs(d[:, 1])) == pytest.approx(0.2)
    # Every vertex lies on the 2-sigma contour: Mahalanobis distance 2.
    m2 = np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov), d)
    np.testing.assert_allclose(m2, 4.0)
    axes, _ = ellipse_axes(cov, 2.0)
    np.testing.assert_allclose(axes, [0.6, 0.2])


def test_two_sigma_polygon_of_a_rotated_covariance_is_rotated():
    a = math.radians(30.0)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    cov = R @ np.diag([0.16, 0.01]) @ R.T
    poly = covariance_ellipse(np.zeros(2), cov, n_sigma=2.0, n=360)
    r = np.hypot(poly[:, 0], poly[:, 1])
    far = poly[np.argmax(r)]
    assert r.max() == pytest.approx(0.8, rel=1e-4)
    assert r.min() == pytest.approx(0.2, rel=1e-3)
    # The major axis points at 30 degrees (or 210: the ellipse is symmetric).
    angle = math.degrees(math.atan2(far[1], far[0])) % 180.0
    assert angle == pytest.approx(30.0, abs=0.6)
    m2 = np.einsum("ij,jk,ik->i", poly, np.linalg.inv(cov), poly)
    np.testing.assert_allclose(m2, 4.0)


def test_ellipse_mapped_to_the_topdown_view_stays_on_the_contour():
    cov = np.array([[0.05, 0.02], [0.02, 0.03]])
    mean = np.array([1.5, 0.4])
    screen = topdown(covariance_ellipse(mean, cov, 2.0))
    M = np.array([[0.0, -1.0], [-1.0, 0.0]])
    cov_s = M @ cov @ M.T
    d = screen - topdown(mean)
    np.testing.assert_allclose(np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov_s), d), 4.0)


def test_circle_polygon_and_closed_contour():
    poly = circle_polygon((10.0, 20.0), 5.0, 16)
    np.testing.assert_allclose(np.hypot(poly[:, 0] - 10.0, poly[:, 1] - 20.0), 5.0)
    np.testing.assert_allclose(poly[0], poly[-1])
    c = closed(np.array([[0, 0], [1, 0], [1, 1]], np.int32))
    assert c.shape == (4, 2) and c.dtype == np.float32
    np.testing.assert_array_equal(c[0], c[-1])


@pytest.mark.parametrize("hue", [0, 15, 30, 60, 90, 120, 150, 175])
def test_hue_rgb_matches_opencv(hue):
    bgr = cv2.cvtColor(np.array([[[hue, 255, 255]]], np.uint8), cv2.COLOR_HSV2BGR)[0, 0]
    assert np.abs(np.array(hue_rgb(hue)) - bgr[::-1].astype(int)).max() <= 2


def test_chi2_bounds():
    # chi-square(2) CDF is 1 - exp(-x / 2).
    assert 1.0 - math.exp(-CHI2_2_LOWER_95 / 2.0) == pytest.approx(0.025)
    assert 1.0 - math.exp(-CHI2_2_UPPER_95 / 2.0) == pytest.approx(0.975)
    assert pytest.approx(7.3778, abs=1e-4) == CHI2_2_UPPER_95


def test_camera_footprint_is_in_front_and_within_range():
    fp = ball.camera_footprint(CAMERA, max_range_m=6.0)
    np.testing.assert_allclose(fp[0], fp[-1])
    assert np.all(fp[:, 0] > 0.0)  # all ahead of the robot
    assert np.hypot(fp[:, 0], fp[:, 1]).max() <= 6.0 + 1e-9
    # The bottom image row is seen on the ground, nearer than the image centre.
    near = CAMERA.pixel_to_ground(CAMERA.cx, H - 1)
    centre = CAMERA.pixel_to_ground(CAMERA.cx, CAMERA.cy)
    assert 0.0 < fp[:, 0].min() <= near[0] + 1e-6 < centre[0]


def test_mask_classes_put_the_ball_over_the_foreground():
    fg = np.zeros((4, 4), np.uint8)
    fg[:, :2] = 1
    ball_mask = np.zeros((4, 4), np.uint8)
    ball_mask[1, 1] = 255  # 0/255 masks count too
    ball_mask[2, 3] = 1
    res = make_result(0, acd=True, foreground=fg, mask=ball_mask)
    cls = ball.mask_classes(res)
    assert cls.dtype == np.uint8
    assert cls[0, 0] == ball.CLASS_FOREGROUND
    assert cls[1, 1] == ball.CLASS_BALL and cls[2, 3] == ball.CLASS_BALL
    assert cls[0, 3] == ball.CLASS_BACKGROUND
    assert ball.mask_classes(make_result(0, acd=False, odm=False)) is None


# ---------------------------------------------------------------------------------------------
# Hand-made frames

INTERVALS = tuple(HueInterval(10 * i, 10 * i + 9) for i in range(18))


def make_result(
    frame: int,
    *,
    acd: bool = True,
    chosen: bool = True,
    odm: bool = True,
    detection: bool = True,
    track: bool = True,
    state: TrackState = TrackState.TRACKING,
    events: tuple[str, ...] = (),
    foreground: np.ndarray | None = None,
    mask: np.ndarray | None = None,
) -> BallFrameResult:
    u, v, r = 150.0 + frame, 160.0, 12.0
    contour = cv2.ellipse2Poly((int(u), int(v)), (int(r), int(r)), 0, 0, 360, 15).astype(np.int32)
    cand = Candidate(INTERVALS[2], contour, (u, v), r, 440.0, 0.03, 0.03)
    other = Candidate(INTERVALS[7], contour + 40, (u + 40, v + 40), 15.0, 300.0, 1.2, 1.2)
    scores = np.full(len(INTERVALS), np.inf)
    scores[2], scores[7] = 0.03, 1.2
    if foreground is None:
        foreground = np.zeros((H, W), np.uint8)
        foreground[140:200, 120:220] = 1
    acd_result = (
        AcdResult(
            "default",
            INTERVALS,
            scores if chosen else np.full(len(INTERVALS), np.inf),
            (cand, other) if chosen else (),
            cand if chosen else None,
            foreground,
        )
        if acd
        else None
    )
    if mask is None:
        mask = np.zeros((H, W), np.uint8)
        if detection:
            cv2.circle(mask, (int(u), int(v)), int(r), 1, -1)
    det = Detection(u, v, r, 450.0, contour) if detection else None
    odm_result = OdmResult(mask, det) if odm else None
    measured = odm and detection
    z = np.array([2.0 + 0.01 * frame, 0.25]) if measured else None
    return BallFrameResult(
        frame=frame,
        stamp_ns=stamp(frame),
        state=state,
        hue=INTERVALS[2] if odm else None,
        acd=acd_result,
        odm=odm_result,
        measurement=z,
        measurement_cov=np.diag([0.02, 0.004]) if measured else None,
        track=TrackEstimate(
            stamp(frame),
            np.array([2.0, 0.25, 0.2, -0.1]),
            np.array(
                [[0.04, 0.01, 0, 0], [0.01, 0.02, 0, 0], [0, 0, 0.1, 0], [0, 0, 0, 0.1]], float
            ),
        )
        if track
        else None,
        innovation=Innovation(np.array([0.03, -0.01]), np.diag([0.03, 0.01]), 0.4)
        if measured
        else None,
        events=events,
    )


def stamp(frame: int) -> int:
    return 1_700_000_000_000_000_000 + frame * 33_333_333


def image(frame: int) -> np.ndarray:
    img = np.full((H, W, 3), (40, 130, 40), np.uint8)
    cv2.circle(img, (150 + frame, 160), 12, (0, 120, 255), -1)
    return img


# The scenario: colour found and tracked; ACD not re-run; missed (coasting); lost (ACD re-runs and
# finds nothing, no ODM, no track); reacquired; tracked with truth missing.
FRAMES = [
    (make_result(0, events=("colour found: hue 20-29",)), True),
    (make_result(1, acd=False), True),
    (make_result(2, acd=False, detection=False, state=TrackState.COASTING), True),
    (
        make_result(
            3, chosen=False, odm=False, detection=False, track=False, state=TrackState.LOST,
            events=("ball lost",),
        ),
        True,
    ),
    (make_result(4, events=("colour found: hue 20-29", "reacquired")), True),
    (make_result(5, acd=False), False),
]  # fmt: skip


def truth_for(frame: int) -> ball.BallTruthView:
    return ball.BallTruthView(2.0, 0.25, 150.0 + frame, 160.0, 12.0, 1.0)


def log_item(rec, item) -> None:
    result, img, truth = item
    ball.log_frame(rec, result, img, truth)


@pytest.fixture(scope="module")
def rrd(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "ball.rrd"
    rec = open_recording(
        "tracklens_test_ball",
        save=path,
        connect=None,
        blueprint=ball.blueprint(),
        properties={"source": "test", "scenario": "hand-made"},
        recording_name="ball test",
    )
    ball.log_static(rec, CAMERA)
    sink = RerunSink(rec, log_item, maxsize=64)
    for result, with_truth in FRAMES:
        truth = truth_for(result.frame) if with_truth else None
        sink.submit(result.frame, result.stamp_ns, (result, image(result.frame), truth))
    sink.close()
    assert sink.dropped == 0 and sink.errors == 0
    return path


@pytest.fixture(scope="module")
def recording(rrd) -> Recording:
    return Recording(rrd)


ALL_FRAMES = [r.frame for r, _ in FRAMES]


def test_the_file_has_the_entity_tree(recording):
    entities = recording.entities()
    for e in [
        ball.IMAGE, ball.MASK, ball.CONTOURS, ball.ENCLOSING, ball.CHOSEN, ball.DETECTION,
        ball.CAMERA_TRUTH, ball.ACD_SCORES, ball.ACD_CHOSEN, ball.TD_ROBOT, ball.TD_GRID,
        ball.TD_FOOTPRINT, ball.TD_MEASUREMENT, ball.TD_TRACK, ball.TD_COVARIANCE, ball.TD_TRUTH,
        f"{ball.DISTANCE}/measurement", f"{ball.DISTANCE}/track", f"{ball.DISTANCE}/truth",
        f"{ball.BEARING}/measurement", f"{ball.BEARING}/track", f"{ball.BEARING}/truth",
        ball.INNOVATION, f"{ball.NIS}/nis", ball.NIS_BOUNDS, ball.EVENTS,
        ball.SCENE_ROBOT, ball.SCENE_FOOTPRINT, ball.SCENE_TRACK, ball.SCENE_COVARIANCE,
        ball.SCENE_MEASUREMENT, ball.SCENE_TRUTH,
    ]:  # fmt: skip
        assert "/" + e in entities, e


def test_the_file_has_both_timelines_with_the_sensor_stamps(recording):
    assert {"frame", "sensor_time"} <= recording.timelines()
    rb = [b for b in recording.batches(ball.IMAGE) if "frame" in b.schema.names]
    frames = [f for b in rb for f in b.column("frame").to_pylist()]
    stamps = [t for b in rb for t in b.column("sensor_time").cast(pa.int64()).to_pylist()]
    assert frames == ALL_FRAMES
    assert stamps == [stamp(f) for f in ALL_FRAMES]


def test_every_frame_has_its_image_and_mask(recording):
    assert recording.frames_with(ball.IMAGE, "EncodedImage:blob") == ALL_FRAMES
    # frame 2 has no ACD and an empty ODM mask: nothing to draw, the mask is cleared
    assert recording.frames_with(ball.MASK, "SegmentationImage:buffer") == [0, 1, 3, 4, 5]
    assert recording.frames_with(ball.MASK, "Clear:is_recursive") == [2]
    # The JPEG decodes to the frame's size.
    blob = recording.value_at(ball.IMAGE, "EncodedImage:blob", 0)
    img = cv2.imdecode(np.frombuffer(bytes(blob[0]), np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (H, W, 3)
    assert recording.values(ball.IMAGE, "EncodedImage:media_type", static=True) == [["image/jpeg"]]


def test_mask_classes_and_annotation_context(recording):
    ctx = recording.values(ball.CAMERA, "AnnotationContext:context", static=True)
    ids = {entry["class_id"] for entry in ctx[0][0]}
    assert ids == {ball.CLASS_BACKGROUND, ball.CLASS_FOREGROUND, ball.CLASS_BALL}
    # only the patch around the non-zero pixels (the foreground's box), placed where it was
    fmt = recording.value_at(ball.MASK, "SegmentationImage:format", 0)[0]
    assert (fmt["width"], fmt["height"]) == (100, 60)
    assert recording.value_at(ball.MASK, "Transform3D:translation", 0) == [[120.0, 140.0, 0.0]]
    buf = np.frombuffer(
        bytes(recording.value_at(ball.MASK, "SegmentationImage:buffer", 0)[0]), np.uint8
    ).reshape(60, 100)
    full = np.zeros((H, W), np.uint8)
    full[140:200, 120:220] = buf
    np.testing.assert_array_equal(full, ball.mask_classes(FRAMES[0][0]))
    values = set(np.unique(buf).tolist())
    assert values == {ball.CLASS_FOREGROUND, ball.CLASS_BALL}


def test_a_frame_without_detection_clears_the_detection(recording):
    shown = recording.frames_with(ball.DETECTION, "Points2D:positions")
    cleared = recording.frames_with(ball.DETECTION, "Clear:is_recursive")
    assert shown == [0, 1, 4, 5]
    assert cleared == [2, 3]
    assert recording.value_at(ball.DETECTION, "Clear:is_recursive", 2) == [False]
    # The measurement, its plots and the innovation go with it.
    assert recording.frames_with(ball.TD_MEASUREMENT, "Clear:is_recursive") == [2, 3]
    for e in (f"{ball.DISTANCE}/measurement", ball.INNOVATION, f"{ball.NIS}/nis"):
        assert recording.frames_with(e, "Scalars:scalars") == [0, 1, 4, 5], e
        assert recording.frames_with(e, "Clear:is_recursive") == [2, 3], e


def test_frames_without_acd_or_track_or_truth_clear_them(recording):
    # ACD ran at 0, 3 (found nothing) and 4.
    assert recording.frames_with(ball.ACD_SCORES, "Boxes2D:centers") == [0, 4]
    # The last sweep stays between runs (its colour is the one in use); a run that found
    # nothing clears it.
    assert recording.frames_with(ball.ACD_SCORES, "Clear:is_recursive") == [3]
    assert recording.frames_with(ball.CONTOURS, "LineStrips2D:strips") == [0, 4]
    assert recording.frames_with(ball.ENCLOSING, "Clear:is_recursive") == [1, 2, 3, 5]
    assert recording.frames_with(ball.CHOSEN, "Ellipses2D:centers") == [0, 4]
    assert recording.frames_with(ball.TD_TRACK, "Clear:is_recursive") == [3]
    assert recording.frames_with(ball.TD_COVARIANCE, "Clear:is_recursive") == [3]
    assert recording.frames_with(ball.TD_TRUTH, "Clear:is_recursive") == [5]
    assert recording.frames_with(ball.CAMERA_TRUTH, "Clear:is_recursive") == [5]


def test_acd_sweep_has_a_bar_per_surviving_interval_and_the_chosen_one(recording):
    centres = np.asarray(recording.value_at(ball.ACD_SCORES, "Boxes2D:centers", 0))
    half = np.asarray(recording.value_at(ball.ACD_SCORES, "Boxes2D:half_sizes", 0))
    # One bar per interval with a candidate (intervals 2 and 7), spanning the interval's hues.
    np.testing.assert_allclose(centres[:, 0] - half[:, 0], [19.5, 69.5])
    np.testing.assert_allclose(centres[:, 0] + half[:, 0], [29.5, 79.5])
    # Bars stand on y = 0 and go up (y is down on screen); height is scale / (1 + score).
    np.testing.assert_allclose(centres[:, 1] + half[:, 1], 0.0, atol=1e-5)
    np.testing.assert_allclose(2 * half[:, 1], [100 / 1.03, 100 / 2.2], rtol=1e-6)
    colors = recording.value_at(ball.ACD_SCORES, "Boxes2D:colors", 0)
    assert len(set(colors)) == 2  # each bar in its own hue
    labels = recording.value_at(ball.ACD_SCORES, "Boxes2D:labels", 0)
    assert labels == ["hue 20-29: score 0.030", "hue 70-79: score 1.200"]
    chosen = np.asarray(recording.value_at(ball.ACD_CHOSEN, "Boxes2D:centers", 0))
    np.testing.assert_allclose(chosen[:, 0], [24.5])
    assert recording.frames_with(ball.ACD_CHOSEN, "Clear:is_recursive") == [3]
    assert "/" + ball.ACD_AXIS in recording.entities()


def test_the_covariance_polygon_matches_the_track_covariance(recording):
    strip = np.asarray(recording.value_at(ball.TD_COVARIANCE, "LineStrips2D:strips", 0)[0])
    result = FRAMES[0][0]
    expected = topdown(covariance_ellipse(result.track.x[:2], result.track.P[:2, :2], ball.N_SIGMA))
    np.testing.assert_allclose(strip, expected, atol=1e-5)
    label = recording.values(ball.TD_COVARIANCE, "LineStrips2D:labels", static=True)[0][0]
    assert "2-sigma" in label


def test_plots_distance_bearing_and_nis_bounds(recording):
    d = recording.value_at(f"{ball.DISTANCE}/track", "Scalars:scalars", 0)[0]
    assert d == pytest.approx(math.hypot(2.0, 0.25))
    b = recording.value_at(f"{ball.BEARING}/truth", "Scalars:scalars", 0)[0]
    assert b == pytest.approx(math.degrees(math.atan2(0.25, 2.0)))
    assert recording.frames_with(ball.NIS_BOUNDS, "Scalars:scalars") == ALL_FRAMES
    bounds = recording.value_at(ball.NIS_BOUNDS, "Scalars:scalars", 3)
    np.testing.assert_allclose(bounds, [CHI2_2_LOWER_95, CHI2_2_UPPER_95])
    innovation = recording.value_at(ball.INNOVATION, "Scalars:scalars", 0)
    np.testing.assert_allclose(innovation, [0.03, -0.01])
    series = recording.values(ball.INNOVATION, "SeriesLines:names", static=True)
    assert series == [["x (forward)", "y (left)"]]
    names = recording.values(f"{ball.DISTANCE}/truth", "SeriesLines:names", static=True)
    assert names == [["truth"]]
    turn = recording.values(ball.TURN_COMMAND, "SeriesLines:names", static=True)
    assert turn == [["turn command (rad/s)"]]  # the one series that had no name or colour


def test_events_are_logged_with_levels(recording):
    texts = recording.values(ball.EVENTS, "TextLog:text", static=False)
    levels = recording.values(ball.EVENTS, "TextLog:level", static=False)
    flat = [(t[0], lv[0]) for t, lv in zip(texts, levels, strict=True)]
    assert ("ball lost", "WARN") in flat
    assert ("reacquired", "INFO") in flat
    assert recording.frames_with(ball.EVENTS, "TextLog:text").count(4) == 2
    run_lines = [t[0] for t in recording.values(RUN_EVENTS, "TextLog:text", static=False)]
    assert any(t.startswith("rerun sink closed") for t in run_lines)
    assert not any(t.startswith("rerun sink closed") for t, _ in flat)  # the run's, not the ball's


def test_recording_properties_are_sent(recording):
    assert recording.values("__properties", "RecordingInfo:name", static=True) == [["ball test"]]
    assert recording.values("__properties/tracklens", "source", static=True) == [["test"]]


def test_the_file_has_a_footer(rrd):
    # LazyStore reads the footer's manifest; a file without its footer cannot be opened this way.
    store = RrdReader(rrd).store()
    assert len(store) > 0


def test_the_default_blueprint_is_in_the_file(rrd):
    reader = RrdReader(rrd)
    assert len(reader.blueprints()) == 1
    bp = Recording(rrd, blueprint=True)
    timeline = bp.values("time_panel", "TimePanelBlueprint:timeline")
    assert timeline == [["frame"]]
    origins = {v[0] for e in bp.entities() for v in bp.values(e, "ViewBlueprint:space_origin")}
    assert origins == {
        ball.ROOT, ball.CAMERA, ball.ACD, ball.EVENTS, ball.TOPDOWN,
        ball.DISTANCE, ball.BEARING, ball.INNOVATION, ball.NIS, ball.MODEL_PROBABILITY,
        ball.TURN_COMMAND,
    }  # fmt: skip
    kinds = {v[0] for e in bp.entities() for v in bp.values(e, "ViewBlueprint:class_identifier")}
    assert kinds == {"2D", "3D", "TextLog", "TimeSeries"}
    names = {v[0] for e in bp.entities() for v in bp.values(e, "ContainerBlueprint:display_name")}
    assert "Ball" in names
    assert bp.values("viewport", "ViewportBlueprint:auto_views") == [[False]]


def test_the_3d_scene_has_the_camera_pinhole_on_its_mount_and_the_track_ellipsoid(recording):
    # the camera: a static pose from the config (mount height, pitch) and pinhole, on the
    # entity whose image it frames
    [translation] = recording.values(ball.CAMERA, "Transform3D:translation", static=True)
    np.testing.assert_allclose(translation[0], [0.0, 0.0, CAMERA.mount_height_m], atol=1e-6)
    [mat] = recording.values(ball.CAMERA, "Transform3D:mat3x3", static=True)
    forward = np.asarray(mat[0]).reshape(3, 3, order="F")[:, 2]  # rerun stores column-major
    assert math.degrees(math.atan2(-forward[2], forward[0])) == pytest.approx(CAMERA.pitch_deg)
    [k] = recording.values(ball.CAMERA, "Pinhole:image_from_camera", static=True)
    assert k[0][0] == pytest.approx(CAMERA.fx)
    assert recording.values(ball.CAMERA, "Pinhole:resolution", static=True) == [[[W, H]]]
    assert recording.values(ball.ROOT, "ViewCoordinates:xyz", static=True)
    assert "/" + ball.SCENE_ROBOT in recording.entities()
    # the track's 2-sigma ellipsoid wherever there is a track, cleared on the lost frame
    tracked = [r.frame for r, _ in FRAMES if r.track is not None]
    assert recording.frames_with(ball.SCENE_COVARIANCE, "Ellipsoids3D:half_sizes") == tracked
    assert recording.frames_with(ball.SCENE_COVARIANCE, "Clear:is_recursive") == [3]
    half = np.asarray(recording.value_at(ball.SCENE_COVARIANCE, "Ellipsoids3D:half_sizes", 0)[0])
    axes, _ = ellipse_axes(FRAMES[0][0].track.P[:2, :2], 2.0)
    np.testing.assert_allclose(half[:2], axes, rtol=1e-5)
    assert recording.frames_with(ball.SCENE_TRACK, "Points3D:positions") == tracked
    measured = [r.frame for r, _ in FRAMES if r.measurement is not None]
    assert recording.frames_with(ball.SCENE_MEASUREMENT, "Points3D:positions") == measured
    # the ball plane lifts the track to the ball's centre
    [lift] = recording.values(ball.BALL_PLANE, "Transform3D:translation", static=True)
    assert lift[0][2] == pytest.approx(ball.BALL_RADIUS_M)


def test_ball_view_is_a_container_that_composes_into_tabs():
    import rerun.blueprint as rrb

    view = ball.ball_view()
    assert isinstance(view, rrb.Container)
    rrb.Blueprint(rrb.Tabs(view, rrb.TextLogView(origin="events", name="other")))


def test_the_detection_label_says_how_it_was_ranged_or_why_it_started_nothing():
    lifted = replace(make_result(1), range_source=RangeSource.RADIUS, ball_height_m=1.25)
    assert range_label(lifted) == ", range from radius, z 1.25 m"
    refusal = StartRefused(RefusalReason.SIZE, 4.0, 12.0, 3.0, None, 0.5, 1)
    refused = replace(make_result(1), state=TrackState.SEARCHING, refusal=refusal)
    assert range_label(refused) == ", no track: size against the geometry"
    assert range_label(make_result(1)) == ""
