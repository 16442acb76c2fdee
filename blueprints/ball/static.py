"""What is logged once per recording: styling, the ACD chart's axes, the robot, the footprint."""

from __future__ import annotations

import numpy as np
import rerun as rr
from tracklens.blueprints.archetypes import ui_radius
from tracklens.blueprints.ball.footprint import camera_footprint
from tracklens.blueprints.ball.paths import (
    ACD_AXIS,
    ACD_CHOSEN,
    ACD_SCORES,
    BEARING,
    CAMERA,
    CAMERA_TRUTH,
    CHOSEN,
    CONTOURS,
    DETECTION,
    DISTANCE,
    ENCLOSING,
    IMAGE,
    INNOVATION,
    MASK,
    MODEL_PROBABILITY,
    NIS,
    NIS_BOUNDS,
    TD_COVARIANCE,
    TD_FOOTPRINT,
    TD_GRID,
    TD_MEASUREMENT,
    TD_ROBOT,
    TD_TRACK,
    TD_TRUTH,
    TURN_COMMAND,
)
from tracklens.blueprints.ball.scene import log_scene_static
from tracklens.blueprints.ball.style import (
    ACD_BAR_SCALE,
    ACD_GRID_SCORES,
    BALL_RADIUS_M,
    BOUND_RGB,
    CHOSEN_RGB,
    CLASS_BACKGROUND,
    CLASS_BALL,
    CLASS_FOREGROUND,
    DETECTION_RGB,
    DRAW_ORDER,
    FOOTPRINT_RGB,
    GRID_RGB,
    MEASUREMENT_RGB,
    MODEL_RGB,
    N_SIGMA,
    N_SIGMA_MASS,
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    ROBOT_RGB,
    TRACK_RGB,
    TRUTH_RGB,
    acd_bar_height,
)
from tracklens.blueprints.common import (
    CHI2_2_LOWER_95,
    CHI2_2_UPPER_95,
    circle_polygon,
    hue_rgb,
    topdown,
)
from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.video import FrameLogger
from tracklens.pipelines.ball.acd import HUE_MAX
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.result import IMM_MODELS


def _robot_outline() -> list[np.ndarray]:
    lx, wy = ROBOT_HALF_LENGTH_M, ROBOT_HALF_WIDTH_M
    body = np.array([[lx, wy], [-lx, wy], [-lx, -wy], [lx, -wy], [lx, wy]])
    heading = np.array([[0.0, 0.0], [lx + 0.25, 0.0]])
    tip = np.array([[lx + 0.15, 0.08], [lx + 0.25, 0.0], [lx + 0.15, -0.08]])
    return [topdown(s) for s in (body, heading, tip)]


def _styles() -> list[tuple[str, rr.AsComponents]]:
    """Constant styling, logged static so each frame carries only its data.

    Static data is not removed by a temporal `Clear` and shadows temporal values of the same
    component, so a component styled here must never be logged per frame (the track's colour,
    which shows coasting, is therefore per frame).
    """
    o = DRAW_ORDER
    return [
        (MASK, rr.SegmentationImage.from_fields(opacity=0.45, draw_order=o[MASK])),
        (
            CONTOURS,
            rr.LineStrips2D.from_fields(
                radii=ui_radius(0.75), show_labels=False, draw_order=o[CONTOURS]
            ),
        ),
        (
            ENCLOSING,
            rr.Ellipses2D.from_fields(
                line_radii=ui_radius(0.75), show_labels=False, draw_order=o[ENCLOSING]
            ),
        ),
        (
            CHOSEN,
            rr.Ellipses2D.from_fields(
                line_radii=ui_radius(2.0),
                colors=CHOSEN_RGB,
                show_labels=False,
                draw_order=o[CHOSEN],
            ),
        ),
        (
            CHOSEN,
            rr.LineStrips2D.from_fields(
                radii=ui_radius(1.5), colors=CHOSEN_RGB, draw_order=o[CHOSEN]
            ),
        ),
        (
            DETECTION,
            rr.Points2D.from_fields(
                radii=ui_radius(3.0), colors=DETECTION_RGB, draw_order=o[DETECTION]
            ),
        ),
        (
            DETECTION,
            rr.Ellipses2D.from_fields(
                line_radii=ui_radius(1.5), colors=DETECTION_RGB, draw_order=o[DETECTION]
            ),
        ),
        (
            DETECTION,
            rr.LineStrips2D.from_fields(
                radii=ui_radius(0.75), colors=DETECTION_RGB, draw_order=o[DETECTION]
            ),
        ),
        (
            CAMERA_TRUTH,
            rr.Ellipses2D.from_fields(
                line_radii=ui_radius(1.0),
                colors=TRUTH_RGB,
                show_labels=False,
                draw_order=o[CAMERA_TRUTH],
            ),
        ),
        (
            ACD_SCORES,
            rr.Boxes2D.from_fields(radii=ui_radius(1.0), show_labels=False, draw_order=2.0),
        ),
        (
            ACD_CHOSEN,  # its label on hover only: drawn, it covered the bars and the hue axis
            rr.Boxes2D.from_fields(
                radii=ui_radius(2.0), colors=CHOSEN_RGB, draw_order=3.0, show_labels=False
            ),
        ),
        (
            TD_MEASUREMENT,
            rr.Points2D.from_fields(
                radii=ui_radius(3.0), colors=MEASUREMENT_RGB, show_labels=False, draw_order=5.0
            ),
        ),
        (
            TD_MEASUREMENT,
            rr.LineStrips2D.from_fields(
                radii=ui_radius(0.75), colors=MEASUREMENT_RGB, draw_order=4.0
            ),
        ),
        (TD_TRACK, rr.Points2D.from_fields(radii=ui_radius(3.5), draw_order=6.0)),
        (TD_TRACK, rr.Arrows2D.from_fields(radii=ui_radius(1.0), draw_order=6.0)),
        (
            TD_COVARIANCE,
            rr.LineStrips2D.from_fields(
                radii=ui_radius(1.25),
                labels=f"track {N_SIGMA:g}-sigma ({N_SIGMA_MASS:.0%})",
                show_labels=False,
                draw_order=5.5,
            ),
        ),
        (
            TD_TRUTH,
            rr.Points2D.from_fields(
                radii=ui_radius(3.0),
                colors=TRUTH_RGB,
                labels="truth",
                show_labels=False,
                draw_order=4.5,
            ),
        ),
    ]


def _log_acd_axis(rec: Recorder) -> None:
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
        rr.LineStrips2D(
            strips, radii=ui_radius(0.5), colors=GRID_RGB, labels=labels, draw_order=0.0
        ),
        rr.Points2D(
            np.column_stack([ticks, np.full(len(ticks), 0.12 * ACD_BAR_SCALE)]),
            radii=ui_radius(0.5),
            colors=GRID_RGB,
            labels=[f"{t:.0f}" for t in ticks],
            draw_order=0.0,
        ),
        rr.Boxes2D(
            mins=np.column_stack([np.arange(0, HUE_MAX, 5.0), np.full(HUE_MAX // 5, 0.02)])
            * [1.0, ACD_BAR_SCALE],
            sizes=np.tile([5.0, 0.05 * ACD_BAR_SCALE], (HUE_MAX // 5, 1)),
            colors=np.array([hue_rgb(h + 2.5) for h in range(0, HUE_MAX, 5)], dtype=np.uint8),
            radii=ui_radius(1.5),
            draw_order=0.0,
        ),
        static=True,
    )


def log_static(
    rec: Recorder,
    camera: PinholeCamera | None = None,
    frames: FrameLogger | None = None,
    ball_radius_m: float = BALL_RADIUS_M,
) -> None:
    """Annotation context, styling, plot series, robot outline and range rings, the 3-D scene's
    robot and styles, all static.

    With `camera`, also the camera's ground footprint in the top-down view and its pose and
    pinhole in the 3-D view. `ball_radius_m`: the height the 3-D view draws the track at
    (the ball's centre at rest) and its size. `frames`: the video
    mode the images are logged in (JPEG when not given; pass the same to `log_frame`). Call once,
    before the first `log_frame` (from any thread: static data needs no timeline).
    """
    rec.log(IMAGE, (frames or FrameLogger()).style(DRAW_ORDER[IMAGE]), static=True)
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

    for model in IMM_MODELS:
        line(f"{MODEL_PROBABILITY}/{model}", f"P({model})", MODEL_RGB[model])
    line(TURN_COMMAND, "turn command (rad/s)", TRACK_RGB)

    _log_acd_axis(rec)

    rings = [topdown(circle_polygon((0.0, 0.0), float(r), 96)) for r in range(1, 7)]
    rec.log(
        TD_GRID,
        rr.LineStrips2D(
            rings,
            radii=ui_radius(0.5),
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
            _robot_outline(), radii=ui_radius(1.5), colors=ROBOT_RGB, labels="robot", draw_order=2.0
        ),
        static=True,
    )
    if camera is not None:
        rec.log(
            TD_FOOTPRINT,
            rr.LineStrips2D(
                [topdown(camera_footprint(camera))],
                radii=ui_radius(1.0),
                colors=FOOTPRINT_RGB,
                labels="camera footprint",
                show_labels=False,
                draw_order=1.0,
            ),
            static=True,
        )
    log_scene_static(rec, camera, ball_radius_m)
