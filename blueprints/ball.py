"""Rerun views of the ball tracker (paper 1): the layout, and one frame's results as archetypes.

Entity tree (all under `ball/`, plus `events`):

- `ball/camera` (pixels): `image` (JPEG), `mask` (SegmentationImage, classes in the
  AnnotationContext logged static on `ball/camera`: 1 = ACD foreground after ground removal,
  2 = ODM ball mask), `contours` and `enclosing` (every ACD candidate, coloured by its hue
  interval), `chosen` (ACD's winner, thick, labelled), `detection` (ODM centroid, enclosing
  circle and blob outline), `truth` (simulator's ball, when given).
- `ball/acd` (a chart drawn in a 2D view: x is OpenCV hue 0..180, bars go up): `axis` (static
  baseline, hue ticks, score gridlines), `scores` (a bar per surviving hue interval in its own hue,
  height `ACD_BAR_SCALE / (1 + score)`, so higher is better and the winner is the tallest; the
  numbers are in each bar's label), `chosen` (the winner, outlined and labelled). Boxes2D rather
  than a BarChart: bars in their hue, and ten times cheaper to log (0.06 vs 0.6 ms).
- `ball/topdown` (robot frame in metres, drawn with `blueprints.common.topdown`: forward is up,
  left is left): `grid` (range rings), `robot` (outline and heading), `footprint` (what the camera
  sees of the ground, when a camera is given to `log_static`), `measurement` (point and its 2-sigma
  polygon), `track` (point and 1 s of velocity), `covariance` (the track's 2-sigma polygon),
  `truth`.
- `ball/plots`: `distance/{measurement,track,truth}` (m), `bearing/{measurement,track,truth}`
  (degrees, left positive), `innovation` (m; two series, x and y), `nis/{nis,bounds95}` (the
  chi-square(2) 2.5% and 97.5% quantiles, two series).
- `events`: TextLog.

Whatever a frame does not have (no ACD run, no detection, no track, no truth) is cleared with
`rr.Clear(recursive=False)` at that frame, so nothing from frame N shows at frame N+1 unless it is
still true. Clears are logged every such frame (not only on change): the sink may drop frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from blueprints.common import (
    CHI2_2_LOWER_95,
    CHI2_2_UPPER_95,
    circle_polygon,
    closed,
    covariance_ellipse,
    hue_rgb,
    topdown,
)
from pipelines.ball.acd import HUE_MAX, HueInterval
from pipelines.ball.ground_plane import PinholeCamera
from pipelines.ball.result import BallFrameResult, TrackState

ROOT = "ball"
CAMERA = f"{ROOT}/camera"
IMAGE = f"{CAMERA}/image"
MASK = f"{CAMERA}/mask"
CONTOURS = f"{CAMERA}/contours"
ENCLOSING = f"{CAMERA}/enclosing"
CHOSEN = f"{CAMERA}/chosen"
DETECTION = f"{CAMERA}/detection"
CAMERA_TRUTH = f"{CAMERA}/truth"
ACD = f"{ROOT}/acd"
ACD_SCORES = f"{ACD}/scores"
ACD_CHOSEN = f"{ACD}/chosen"
ACD_AXIS = f"{ACD}/axis"
TOPDOWN = f"{ROOT}/topdown"
TD_GRID = f"{TOPDOWN}/grid"
TD_ROBOT = f"{TOPDOWN}/robot"
TD_FOOTPRINT = f"{TOPDOWN}/footprint"
TD_MEASUREMENT = f"{TOPDOWN}/measurement"
TD_TRACK = f"{TOPDOWN}/track"
TD_COVARIANCE = f"{TOPDOWN}/covariance"
TD_TRUTH = f"{TOPDOWN}/truth"
PLOTS = f"{ROOT}/plots"
DISTANCE = f"{PLOTS}/distance"
BEARING = f"{PLOTS}/bearing"
INNOVATION = f"{PLOTS}/innovation"
NIS = f"{PLOTS}/nis"
NIS_BOUNDS = f"{NIS}/bounds95"
EVENTS = "events"

N_SIGMA = 2.0
# Probability mass inside the n-sigma ellipse of a 2D Gaussian: 1 - exp(-n^2 / 2).
N_SIGMA_MASS = 1.0 - math.exp(-(N_SIGMA**2) / 2.0)

# Mask classes (the SegmentationImage's values).
CLASS_BACKGROUND = 0
CLASS_FOREGROUND = 1
CLASS_BALL = 2

# Colours.
MEASUREMENT_RGB = (255, 140, 0)
TRACK_RGB = (40, 120, 255)
COASTING_RGB = (130, 150, 190)
TRUTH_RGB = (0, 200, 80)
CHOSEN_RGB = (255, 230, 0)
DETECTION_RGB = (255, 0, 60)
ROBOT_RGB = (220, 220, 220)
GRID_RGB = (90, 90, 90)
FOOTPRINT_RGB = (120, 120, 160)
BOUND_RGB = (150, 150, 150)

# Draw order in the camera view (higher is on top).
_ORDER = {IMAGE: 0.0, MASK: 1.0, CONTOURS: 2.0, ENCLOSING: 3.0, CHOSEN: 4.0, DETECTION: 5.0}
_ORDER[CAMERA_TRUTH] = 6.0

# ACD sweep chart: hue on x (0..180), bar height ACD_BAR_SCALE / (1 + score) drawn upwards.
ACD_BAR_SCALE = 100.0
ACD_GRID_SCORES = (0.0, 0.1, 0.5, 1.0)

# Top-down view: metres drawn in Spatial2DView coordinates (sx = -y, sy = -x).
TOPDOWN_RANGE_M = 6.0
ROBOT_HALF_LENGTH_M = 0.25
ROBOT_HALF_WIDTH_M = 0.22


def _ui(points: float) -> float:
    """A radius in UI points (constant on screen whatever the zoom); rerun encodes it negative."""
    return -abs(points)


@dataclass(frozen=True)
class BallTruthView:
    """The simulator's truth for the ball, as the app hands it over (no drivers types here).

    x_m, y_m: ball centre in the robot frame (m); u, v, radius_px: its image (px, NaN when it
    projects behind the camera); visible_fraction: 0..1 of the ball's disc not occluded/cropped.
    """

    x_m: float
    y_m: float
    u: float
    v: float
    radius_px: float
    visible_fraction: float


# --------------------------------------------------------------------------------------------
# Layout


def ball_view() -> rrb.Horizontal:
    """The ball pipeline's container (a follower pipeline can put it in a tab next to its own)."""
    camera = rrb.Spatial2DView(origin=CAMERA, name="Camera: mask, ACD candidates, detection")
    acd = rrb.Spatial2DView(
        origin=ACD,
        name="ACD sweep: a bar per hue interval, height 1/(1+score), higher is better",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[-8.0, HUE_MAX + 8.0], y_range=[-1.12 * ACD_BAR_SCALE, 0.2 * ACD_BAR_SCALE]
        ),
        background=(25, 25, 25),
    )
    events = rrb.TextLogView(origin=EVENTS, name="Events")
    top = rrb.Spatial2DView(
        origin=TOPDOWN,
        name="Top-down, robot frame (m; forward up): measurement orange, track blue, truth green",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[-0.5 * TOPDOWN_RANGE_M, 0.5 * TOPDOWN_RANGE_M],
            y_range=[-TOPDOWN_RANGE_M, 0.6],
        ),
        background=(20, 20, 20),
    )
    legend = rrb.PlotLegend(corner=rrb.Corner2D.LeftTop)
    plots = rrb.Grid(
        rrb.TimeSeriesView(origin=DISTANCE, name="Distance (m)", plot_legend=legend),
        rrb.TimeSeriesView(origin=BEARING, name="Bearing (deg, left +)", plot_legend=legend),
        rrb.TimeSeriesView(origin=INNOVATION, name="Innovation (m)", plot_legend=legend),
        rrb.TimeSeriesView(origin=NIS, name="NIS with chi2(2) 95% bounds", plot_legend=legend),
        grid_columns=2,
        name="Plots",
    )
    return rrb.Horizontal(
        rrb.Vertical(
            camera,
            rrb.Horizontal(acd, events, column_shares=[3, 2]),
            row_shares=[3, 1.4],
        ),
        rrb.Vertical(top, plots, row_shares=[1, 1]),
        column_shares=[3, 2],
        name="Ball",
    )


def blueprint() -> rrb.Blueprint:
    """The full default blueprint: the ball container, the time panel on the `frame` timeline."""
    return rrb.Blueprint(
        ball_view(),
        rrb.TimePanel(timeline="frame", state="expanded"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_views=False,
    )


# --------------------------------------------------------------------------------------------
# Static data


def _robot_outline() -> list[np.ndarray]:
    lx, wy = ROBOT_HALF_LENGTH_M, ROBOT_HALF_WIDTH_M
    body = np.array([[lx, wy], [-lx, wy], [-lx, -wy], [lx, -wy], [lx, wy]])
    heading = np.array([[0.0, 0.0], [lx + 0.25, 0.0]])
    tip = np.array([[lx + 0.15, 0.08], [lx + 0.25, 0.0], [lx + 0.15, -0.08]])
    return [topdown(s) for s in (body, heading, tip)]


def camera_footprint(camera: PinholeCamera, max_range_m: float = TOPDOWN_RANGE_M) -> np.ndarray:
    """The image border projected on the ground (robot frame, m), closed; clipped at max_range_m.

    Border pixels above the horizon, or seen farther than max_range_m, are put at max_range_m
    along their ray's horizontal direction.
    """
    w, h = camera.width - 1, camera.height - 1
    n = 16
    s = np.linspace(0.0, 1.0, n, endpoint=False)
    border = np.concatenate(
        [
            np.column_stack([s * w, np.full(n, h)]),  # bottom, left to right
            np.column_stack([np.full(n, w), h - s * h]),  # right, bottom to top
            np.column_stack([w - s * w, np.zeros(n)]),  # top, right to left
            np.column_stack([np.zeros(n), s * h]),  # left, top to bottom
        ]
    )
    pts = []
    for u, v in border:
        g = camera.pixel_to_ground(float(u), float(v))
        if g is None or float(np.hypot(*g)) > max_range_m:
            d = camera.ray(float(u), float(v))[:2]
            norm = float(np.hypot(*d))
            if norm < 1e-12:
                continue
            g = d / norm * max_range_m
        pts.append(g)
    return closed(np.asarray(pts))


def _styles() -> list[tuple[str, rr.AsComponents]]:
    """Constant styling, logged static so each frame carries only its data.

    Static data is not removed by a temporal `Clear` and shadows temporal values of the same
    component, so a component styled here must never be logged per frame (the track's colour,
    which shows coasting, is therefore per frame).
    """
    o = _ORDER
    return [
        (IMAGE, rr.EncodedImage.from_fields(media_type="image/jpeg", draw_order=o[IMAGE])),
        (MASK, rr.SegmentationImage.from_fields(opacity=0.45, draw_order=o[MASK])),
        (
            CONTOURS,
            rr.LineStrips2D.from_fields(radii=_ui(0.75), show_labels=False, draw_order=o[CONTOURS]),
        ),
        (
            ENCLOSING,
            rr.Ellipses2D.from_fields(
                line_radii=_ui(0.75), show_labels=False, draw_order=o[ENCLOSING]
            ),
        ),
        (
            CHOSEN,
            rr.Ellipses2D.from_fields(
                line_radii=_ui(2.0), colors=CHOSEN_RGB, show_labels=False, draw_order=o[CHOSEN]
            ),
        ),
        (
            CHOSEN,
            rr.LineStrips2D.from_fields(radii=_ui(1.5), colors=CHOSEN_RGB, draw_order=o[CHOSEN]),
        ),
        (
            DETECTION,
            rr.Points2D.from_fields(radii=_ui(3.0), colors=DETECTION_RGB, draw_order=o[DETECTION]),
        ),
        (
            DETECTION,
            rr.Ellipses2D.from_fields(
                line_radii=_ui(1.5), colors=DETECTION_RGB, draw_order=o[DETECTION]
            ),
        ),
        (
            DETECTION,
            rr.LineStrips2D.from_fields(
                radii=_ui(0.75), colors=DETECTION_RGB, draw_order=o[DETECTION]
            ),
        ),
        (
            CAMERA_TRUTH,
            rr.Ellipses2D.from_fields(
                line_radii=_ui(1.0), colors=TRUTH_RGB, show_labels=False, draw_order=o[CAMERA_TRUTH]
            ),
        ),
        (ACD_SCORES, rr.Boxes2D.from_fields(radii=_ui(1.0), show_labels=False, draw_order=2.0)),
        (
            ACD_CHOSEN,
            rr.Boxes2D.from_fields(radii=_ui(2.0), colors=CHOSEN_RGB, draw_order=3.0),
        ),
        (
            TD_MEASUREMENT,
            rr.Points2D.from_fields(
                radii=_ui(3.0), colors=MEASUREMENT_RGB, show_labels=False, draw_order=5.0
            ),
        ),
        (
            TD_MEASUREMENT,
            rr.LineStrips2D.from_fields(radii=_ui(0.75), colors=MEASUREMENT_RGB, draw_order=4.0),
        ),
        (TD_TRACK, rr.Points2D.from_fields(radii=_ui(3.5), draw_order=6.0)),
        (TD_TRACK, rr.Arrows2D.from_fields(radii=_ui(1.0), draw_order=6.0)),
        (
            TD_COVARIANCE,
            rr.LineStrips2D.from_fields(
                radii=_ui(1.25),
                labels=f"track {N_SIGMA:g}-sigma ({N_SIGMA_MASS:.0%})",
                show_labels=False,
                draw_order=5.5,
            ),
        ),
        (
            TD_TRUTH,
            rr.Points2D.from_fields(
                radii=_ui(3.0), colors=TRUTH_RGB, labels="truth", show_labels=False, draw_order=4.5
            ),
        ),
    ]


def _log_acd_axis(rec: rr.RecordingStream) -> None:
    """Static axes of the ACD sweep chart: baseline, hue ticks with a colour strip, score lines."""
    strips = [np.array([[0.0, 0.0], [HUE_MAX, 0.0]])]
    labels = ["hue (OpenCV, 0..180)"]
    for score in ACD_GRID_SCORES[1:]:
        y = -acd_bar_height(score)
        strips.append(np.array([[0.0, y], [HUE_MAX, y]]))
        labels.append(f"score {score:g}")
    ticks = np.arange(0, HUE_MAX + 1, 30, dtype=np.float64)
    rec.log(
        ACD_AXIS,
        rr.LineStrips2D(strips, radii=_ui(0.5), colors=GRID_RGB, labels=labels, draw_order=0.0),
        rr.Points2D(
            np.column_stack([ticks, np.full(len(ticks), 0.12 * ACD_BAR_SCALE)]),
            radii=_ui(0.5),
            colors=GRID_RGB,
            labels=[f"{t:.0f}" for t in ticks],
            draw_order=0.0,
        ),
        rr.Boxes2D(
            mins=np.column_stack([np.arange(0, HUE_MAX, 5.0), np.full(HUE_MAX // 5, 0.02)])
            * [1.0, ACD_BAR_SCALE],
            sizes=np.tile([5.0, 0.05 * ACD_BAR_SCALE], (HUE_MAX // 5, 1)),
            colors=np.array([hue_rgb(h + 2.5) for h in range(0, HUE_MAX, 5)], dtype=np.uint8),
            radii=_ui(1.5),
            draw_order=0.0,
        ),
        static=True,
    )


def log_static(rec: rr.RecordingStream, camera: PinholeCamera | None = None) -> None:
    """Annotation context, styling, plot series, robot outline and range rings, all static.

    With `camera`, also the camera's ground footprint in the top-down view. Call once, before
    the first `log_frame` (from any thread: static data needs no timeline).
    """
    rec.log(
        CAMERA,
        rr.AnnotationContext(
            [
                rr.AnnotationInfo(id=CLASS_BACKGROUND, label="background", color=(0, 0, 0, 0)),
                rr.AnnotationInfo(
                    id=CLASS_FOREGROUND,
                    label="ACD foreground (ground removed)",
                    color=(0, 160, 255),
                ),
                rr.AnnotationInfo(id=CLASS_BALL, label="ODM ball mask", color=(255, 0, 200)),
            ]
        ),
        static=True,
    )
    for path, style in _styles():
        rec.log(path, style, static=True)

    def line(path: str, name: str, rgb: tuple[int, int, int], width: float = 1.5) -> None:
        rec.log(path, rr.SeriesLines(names=name, colors=rgb, widths=width), static=True)

    def points(path: str, name: str, rgb: tuple[int, int, int]) -> None:
        rec.log(
            path,
            rr.SeriesPoints(names=name, colors=rgb, markers="circle", marker_sizes=2.0),
            static=True,
        )

    points(f"{DISTANCE}/measurement", "measurement", MEASUREMENT_RGB)
    line(f"{DISTANCE}/track", "track", TRACK_RGB)
    line(f"{DISTANCE}/truth", "truth", TRUTH_RGB)
    points(f"{BEARING}/measurement", "measurement", MEASUREMENT_RGB)
    line(f"{BEARING}/track", "track", TRACK_RGB)
    line(f"{BEARING}/truth", "truth", TRUTH_RGB)
    rec.log(
        INNOVATION,
        rr.SeriesLines(
            names=["x (forward)", "y (left)"], colors=[(230, 80, 80), (80, 200, 230)], widths=1.5
        ),
        static=True,
    )
    points(f"{NIS}/nis", "NIS", MEASUREMENT_RGB)
    rec.log(
        NIS_BOUNDS,
        rr.SeriesLines(
            names=[
                f"chi2(2) 2.5% = {CHI2_2_LOWER_95:.3f}",
                f"chi2(2) 97.5% = {CHI2_2_UPPER_95:.2f}",
            ],
            colors=[BOUND_RGB, BOUND_RGB],
            widths=1.0,
        ),
        static=True,
    )

    _log_acd_axis(rec)

    rings = [topdown(circle_polygon((0.0, 0.0), float(r), 96)) for r in range(1, 7)]
    rec.log(
        TD_GRID,
        rr.LineStrips2D(
            rings,
            radii=_ui(0.5),
            colors=GRID_RGB,
            labels=[f"{r} m" for r in range(1, 7)],
            show_labels=False,
            draw_order=0.0,
        ),
        static=True,
    )
    rec.log(
        TD_ROBOT,
        rr.LineStrips2D(
            _robot_outline(), radii=_ui(1.5), colors=ROBOT_RGB, labels="robot", draw_order=2.0
        ),
        static=True,
    )
    if camera is not None:
        rec.log(
            TD_FOOTPRINT,
            rr.LineStrips2D(
                [topdown(camera_footprint(camera))],
                radii=_ui(1.0),
                colors=FOOTPRINT_RGB,
                labels="camera footprint",
                show_labels=False,
                draw_order=1.0,
            ),
            static=True,
        )


# --------------------------------------------------------------------------------------------
# Per frame

_CLEAR = rr.Clear(recursive=False)
_NIS_BOUNDS = rr.Scalars([CHI2_2_LOWER_95, CHI2_2_UPPER_95])


def _bearing_deg(x: float, y: float) -> float:
    return math.degrees(math.atan2(y, x))


def _scalar_or_clear(rec: rr.RecordingStream, path: str, value: float | None) -> None:
    if value is None or not math.isfinite(value):
        rec.log(path, _CLEAR)
    else:
        rec.log(path, rr.Scalars(value))


def encode_jpeg(image_bgr: np.ndarray, quality: int = 80) -> bytes:
    ok, buf = cv2.imencode(".jpg", image_bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("cv2.imencode failed on the camera frame")
    return buf.tobytes()


def mask_classes(result: BallFrameResult) -> np.ndarray | None:
    """The SegmentationImage for this frame: ACD foreground (1) under the ODM ball mask (2).

    Any non-zero mask pixel counts (0/1 and 0/255 masks both work).
    """
    fg = None if result.acd is None else result.acd.foreground
    ball = None if result.odm is None else result.odm.mask
    if fg is None and ball is None:
        return None
    if ball is not None:
        ball = cv2.threshold(np.asarray(ball, np.uint8), 0, CLASS_BALL, cv2.THRESH_BINARY)[1]
    if fg is None:
        return ball
    fg = cv2.threshold(np.asarray(fg, np.uint8), 0, CLASS_FOREGROUND, cv2.THRESH_BINARY)[1]
    return fg if ball is None else cv2.max(fg, ball)


def _log_camera(
    rec: rr.RecordingStream,
    result: BallFrameResult,
    image_bgr: np.ndarray,
    truth: BallTruthView | None,
    jpeg_quality: int,
) -> None:
    rec.log(IMAGE, rr.EncodedImage.from_fields(blob=encode_jpeg(image_bgr, jpeg_quality)))
    cls = mask_classes(result)
    rec.log(MASK, _CLEAR if cls is None else rr.SegmentationImage(cls))

    acd = result.acd
    if acd is None or not acd.candidates:
        rec.log(CONTOURS, _CLEAR)
        rec.log(ENCLOSING, _CLEAR)
    else:
        colors = np.array([hue_rgb(c.interval.centre) for c in acd.candidates], dtype=np.uint8)
        labels = [
            f"hue {c.interval}: err {c.relative_error:.3f}, score {c.score:.3f}, r {c.radius:.0f}px"
            for c in acd.candidates
        ]
        rec.log(
            CONTOURS,
            rr.LineStrips2D(
                [closed(c.contour) for c in acd.candidates], colors=colors, labels=labels
            ),
        )
        rec.log(
            ENCLOSING,
            rr.Ellipses2D(
                centers=np.array([c.centre for c in acd.candidates], dtype=np.float32),
                half_sizes=np.repeat(
                    np.array([[c.radius] for c in acd.candidates], dtype=np.float32), 2, axis=1
                ),
                colors=colors,
                labels=labels,
            ),
        )
    chosen = None if acd is None else acd.chosen
    if chosen is None:
        rec.log(CHOSEN, _CLEAR)
    else:
        rec.log(
            CHOSEN,
            rr.Ellipses2D(
                centers=[chosen.centre],
                half_sizes=[(chosen.radius, chosen.radius)],
                labels=f"ACD chosen: hue {chosen.interval}, err {chosen.relative_error:.3f} "
                f"({acd.mode})",
            ),
            rr.LineStrips2D([closed(chosen.contour)]),
        )

    det = None if result.odm is None else result.odm.detection
    if det is None:
        rec.log(DETECTION, _CLEAR)
    else:
        hue = "" if result.hue is None else f"hue {result.hue}, "
        rec.log(
            DETECTION,
            rr.Points2D(
                [(det.u, det.v)],
                labels=f"ball {hue}({det.u:.0f}, {det.v:.0f}) r {det.radius_px:.0f}px",
            ),
            rr.Ellipses2D(centers=[(det.u, det.v)], half_sizes=[(det.radius_px, det.radius_px)]),
            rr.LineStrips2D([closed(det.contour)]),
        )

    if truth is None or not (math.isfinite(truth.u) and math.isfinite(truth.v)):
        rec.log(CAMERA_TRUTH, _CLEAR)
    else:
        r = truth.radius_px if math.isfinite(truth.radius_px) else 0.0
        rec.log(
            CAMERA_TRUTH,
            rr.Ellipses2D(
                centers=[(truth.u, truth.v)],
                half_sizes=[(r, r)],
                labels=f"truth (visible {truth.visible_fraction:.0%})",
            ),
        )


def _interval_width(iv: HueInterval) -> float:
    return float((iv.hi - iv.lo) % HUE_MAX + 1)


def acd_bar_height(score: float) -> float:
    """Bar height in the ACD sweep chart for a score (lower is better): scale / (1 + score)."""
    return ACD_BAR_SCALE / (1.0 + max(float(score), 0.0))


def acd_bars(intervals: list[HueInterval], scores: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Boxes2D centres and half sizes of the sweep's bars (drawn upwards: y is down on screen)."""
    half_w = np.array([_interval_width(iv) / 2.0 for iv in intervals])
    x = np.array([iv.lo for iv in intervals], dtype=np.float64) + half_w - 0.5
    h = np.array([acd_bar_height(sc) for sc in scores])
    return np.column_stack([x, -h / 2.0]), np.column_stack([half_w, h / 2.0])


def _log_acd(rec: rr.RecordingStream, result: BallFrameResult) -> None:
    """The hue sweep, on frames where ACD ran. Between runs the last sweep stays on screen: its
    winner is the colour still in use (the camera overlays of its candidates do not stay)."""
    acd = result.acd
    if acd is None:
        return
    scores = np.asarray(acd.interval_scores, dtype=np.float64)
    if not np.isfinite(scores).any():
        rec.log(ACD_SCORES, _CLEAR)
    else:
        keep = np.flatnonzero(np.isfinite(scores))
        ivs = [acd.intervals[i] for i in keep]
        centres, half_sizes = acd_bars(ivs, scores[keep].tolist())
        rec.log(
            ACD_SCORES,
            rr.Boxes2D(
                centers=centres,
                half_sizes=half_sizes,
                colors=np.array([hue_rgb(iv.centre) for iv in ivs], dtype=np.uint8),
                labels=[
                    f"hue {iv}: score {sc:.3f}" for iv, sc in zip(ivs, scores[keep], strict=True)
                ],
            ),
        )
    chosen = acd.chosen
    if chosen is None:
        rec.log(ACD_CHOSEN, _CLEAR)
    else:
        centres, half_sizes = acd_bars([chosen.interval], [chosen.score])
        rec.log(
            ACD_CHOSEN,
            rr.Boxes2D(
                centers=centres,
                half_sizes=half_sizes,
                labels=f"frame {result.frame}: chosen hue {chosen.interval}, "
                f"score {chosen.score:.3f} ({acd.mode})",
            ),
        )


def _log_topdown_and_plots(
    rec: rr.RecordingStream, result: BallFrameResult, truth: BallTruthView | None
) -> None:
    z = result.measurement
    if z is None:
        rec.log(TD_MEASUREMENT, _CLEAR)
        _scalar_or_clear(rec, f"{DISTANCE}/measurement", None)
        _scalar_or_clear(rec, f"{BEARING}/measurement", None)
    else:
        zx, zy = float(z[0]), float(z[1])
        parts: list[rr.AsComponents] = [
            rr.Points2D(topdown(np.array([[zx, zy]])), labels=f"measurement ({zx:.2f}, {zy:.2f}) m")
        ]
        if result.measurement_cov is not None:
            parts.append(
                rr.LineStrips2D([topdown(covariance_ellipse(z, result.measurement_cov, N_SIGMA))])
            )
        rec.log(TD_MEASUREMENT, *parts)
        _scalar_or_clear(rec, f"{DISTANCE}/measurement", math.hypot(zx, zy))
        _scalar_or_clear(rec, f"{BEARING}/measurement", _bearing_deg(zx, zy))

    track = result.track
    if track is None:
        rec.log(TD_TRACK, _CLEAR)
        rec.log(TD_COVARIANCE, _CLEAR)
        _scalar_or_clear(rec, f"{DISTANCE}/track", None)
        _scalar_or_clear(rec, f"{BEARING}/track", None)
    else:
        px, py, vx, vy = (float(a) for a in np.asarray(track.x).reshape(-1)[:4])
        rgb = COASTING_RGB if result.state == TrackState.COASTING else TRACK_RGB
        p = topdown(np.array([[px, py]]))
        rec.log(
            TD_TRACK,
            rr.Points2D(
                p,
                colors=rgb,
                labels=f"track {result.state}: ({px:.2f}, {py:.2f}) m, "
                f"{math.hypot(vx, vy):.2f} m/s",
            ),
            # 1 s of motion; topdown is linear, so it maps vectors as well as points.
            rr.Arrows2D(origins=p, vectors=topdown(np.array([[vx, vy]])), colors=rgb),
        )
        rec.log(
            TD_COVARIANCE,
            rr.LineStrips2D(
                [topdown(covariance_ellipse((px, py), np.asarray(track.P)[:2, :2], N_SIGMA))],
                colors=rgb,
            ),
        )
        _scalar_or_clear(rec, f"{DISTANCE}/track", math.hypot(px, py))
        _scalar_or_clear(rec, f"{BEARING}/track", _bearing_deg(px, py))

    if truth is None:
        rec.log(TD_TRUTH, _CLEAR)
        _scalar_or_clear(rec, f"{DISTANCE}/truth", None)
        _scalar_or_clear(rec, f"{BEARING}/truth", None)
    else:
        rec.log(TD_TRUTH, rr.Points2D(topdown(np.array([[truth.x_m, truth.y_m]]))))
        _scalar_or_clear(rec, f"{DISTANCE}/truth", math.hypot(truth.x_m, truth.y_m))
        _scalar_or_clear(rec, f"{BEARING}/truth", _bearing_deg(truth.x_m, truth.y_m))

    inn = result.innovation
    if inn is None:
        rec.log(INNOVATION, _CLEAR)
        _scalar_or_clear(rec, f"{NIS}/nis", None)
    else:
        y = np.asarray(inn.y, dtype=np.float64).reshape(-1)
        if np.isfinite(y[:2]).all():
            rec.log(INNOVATION, rr.Scalars(y[:2]))
        else:
            rec.log(INNOVATION, _CLEAR)
        _scalar_or_clear(rec, f"{NIS}/nis", float(inn.nis))
    rec.log(NIS_BOUNDS, _NIS_BOUNDS)


def event_level(text: str) -> str:
    """TextLog level of a pipeline event: losing the ball is a warning, the rest is info."""
    return rr.TextLogLevel.WARN if "lost" in text.lower() else rr.TextLogLevel.INFO


def log_frame(
    rec: rr.RecordingStream,
    result: BallFrameResult,
    image_bgr: np.ndarray,
    truth: BallTruthView | None = None,
    *,
    jpeg_quality: int = 80,
) -> None:
    """Log everything of one frame. The caller has set the timelines on `rec` in this thread.

    Encodes the JPEG here: call it from the logging thread (app.rerun_sink), not the control path.
    Styling comes from `log_static`, which must have been called once on `rec`.
    """
    _log_camera(rec, result, image_bgr, truth, jpeg_quality)
    _log_acd(rec, result)
    _log_topdown_and_plots(rec, result, truth)
    for text in result.events:
        rec.log(EVENTS, rr.TextLog(text, level=event_level(text)))
