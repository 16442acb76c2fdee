"""What is logged once per recording: the annotation context, styling, plot series, the robot,
range rings and the safety circle."""

from __future__ import annotations

import numpy as np
import rerun as rr
from tracklens.blueprints.archetypes import ui_radius
from tracklens.blueprints.common import circle_polygon, topdown
from tracklens.blueprints.follow.paths import (
    CAMERA_IDS,
    CLEARANCE,
    DISTANCE,
    PAN,
    ROOT,
    SECTORS,
    SPEED,
    STEERING,
    TD_CAMERAS,
    TD_COMMAND,
    TD_GRID,
    TD_LASER,
    TD_ROBOT,
    TD_SECTORS,
    TD_TARGET,
    TD_TRUTH,
    TILT,
    centroid_entity,
    grid_entity,
    image_entity,
    region_entity,
)
from tracklens.blueprints.follow.scene import log_scene_static
from tracklens.blueprints.follow.style import (
    CAMERA_RGB,
    CENTROID_RGB,
    CLASS_BACKGROUND,
    CLASS_MOTION,
    CLASS_REGION,
    COMMAND_RGB,
    ESTIMATE_RGB,
    GRID_RGB,
    LASER_RGB,
    MOTION_RGB,
    REGION_RGB,
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    ROBOT_RGB,
    SAFETY_RGB,
    TRUTH_RGB,
)
from tracklens.blueprints.follow.views import DEFAULT_SECTORS, CameraLayout, SectorLayout
from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.video import FrameLogger


def _robot_outline() -> list[np.ndarray]:
    lx, wy = ROBOT_HALF_LENGTH_M, ROBOT_HALF_WIDTH_M
    body = np.array([[lx, wy], [-lx, wy], [-lx, -wy], [lx, -wy], [lx, wy]])
    heading = np.array([[0.0, 0.0], [lx + 0.2, 0.0]])
    return [topdown(s) for s in (body, heading)]


def _styles() -> list[tuple[str, rr.AsComponents]]:
    """Constant styling, logged static (never log the same component per frame: static wins)."""
    out: list[tuple[str, rr.AsComponents]] = []
    for cid in CAMERA_IDS:
        out += [
            (region_entity(cid), rr.SegmentationImage.from_fields(opacity=0.5, draw_order=1.0)),
            (grid_entity(cid), rr.Boxes2D.from_fields(show_labels=False, draw_order=2.0)),
            (
                centroid_entity(cid),
                rr.Points2D.from_fields(radii=ui_radius(4.0), colors=CENTROID_RGB, draw_order=3.0),
            ),
        ]
    out += [
        (TD_LASER, rr.Points2D.from_fields(radii=ui_radius(1.5), colors=LASER_RGB, draw_order=3.0)),
        (TD_SECTORS, rr.LineStrips2D.from_fields(radii=ui_radius(1.5), draw_order=2.0)),
        (  # labels on hover only: drawn, they pile up on the robot (the pan is a plot)
            TD_CAMERAS,
            rr.LineStrips2D.from_fields(radii=ui_radius(1.0), draw_order=2.5, show_labels=False),
        ),
        (TD_COMMAND, rr.Arrows2D.from_fields(radii=ui_radius(2.5), draw_order=6.0)),
        (
            TD_TARGET,
            rr.Points2D.from_fields(radii=ui_radius(5.0), colors=ESTIMATE_RGB, draw_order=5.0),
        ),
        (  # the truth's label on hover only: it sat on the estimate's (its distance is a plot)
            TD_TRUTH,
            rr.Points2D.from_fields(
                radii=ui_radius(4.0), colors=TRUTH_RGB, draw_order=4.5, show_labels=False
            ),
        ),
    ]
    return out


def log_static(
    rec: Recorder,
    sectors: SectorLayout = DEFAULT_SECTORS,
    frames: FrameLogger | None = None,
    cameras: tuple[CameraLayout, ...] = (),
) -> None:
    """Annotation context, styling, plot series, robot, range rings and safety circle, the 3-D
    scene's robot, styles and each camera's pinhole (`cameras`), all static.

    `frames`: the video mode the images are logged in (JPEG when not given; pass the same to
    `log_frame`)."""
    for cid in CAMERA_IDS:
        rec.log(image_entity(cid), (frames or FrameLogger()).style(0.0), static=True)
    rec.log(
        ROOT,
        rr.AnnotationContext(
            [
                rr.AnnotationInfo(id=CLASS_BACKGROUND, label="background", color=(0, 0, 0, 0)),
                rr.AnnotationInfo(id=CLASS_REGION, label="grown region", color=REGION_RGB),
                rr.AnnotationInfo(
                    id=CLASS_MOTION, label="motion (colour learning)", color=MOTION_RGB
                ),
            ]
        ),
        static=True,
    )
    for path, style in _styles():
        rec.log(path, style, static=True)

    def line(path: str, name: str, rgb: tuple[int, int, int], width: float = 1.5) -> None:
        rec.log(path, rr.SeriesLines(names=name, colors=rgb, widths=width), static=True)

    for cid in CAMERA_IDS:
        rgb = CAMERA_RGB.get(cid, (200, 200, 200))
        line(f"{PAN}/{cid}", cid, rgb)
        line(f"{TILT}/{cid}", cid, rgb)
        faint = (rgb[0] * 11 // 20, rgb[1] * 11 // 20, rgb[2] * 11 // 20)  # thin and darker
        line(f"{PAN}/{cid}/command", f"{cid} command", faint, 1.0)
        line(f"{TILT}/{cid}/command", f"{cid} command", faint, 1.0)
    line(STEERING, "phi", COMMAND_RGB)
    line(f"{SPEED}/linear", "linear (m/s)", (80, 200, 230))
    line(f"{SPEED}/angular", "angular (rad/s)", (230, 120, 80))
    line(f"{SECTORS}/front", "front", (230, 230, 230))
    line(f"{SECTORS}/left", "left", (80, 200, 230))
    line(f"{SECTORS}/right", "right", (230, 120, 80))
    line(f"{SECTORS}/safety", f"safety {sectors.safety_m * 100:.0f} cm", SAFETY_RGB, 1.0)
    line(f"{DISTANCE}/estimate", "triangulated", ESTIMATE_RGB)
    line(f"{DISTANCE}/truth", "truth", TRUTH_RGB)
    line(CLEARANCE, "clearance (truth)", TRUTH_RGB)

    rings = [topdown(circle_polygon((0.0, 0.0), float(r), 96)) for r in range(1, 7)]
    rings.append(topdown(circle_polygon((0.0, 0.0), sectors.safety_m, 64)))
    rec.log(
        TD_GRID,
        rr.LineStrips2D(
            rings,
            radii=ui_radius(0.5),
            colors=[GRID_RGB] * 6 + [SAFETY_RGB],
            labels=[f"{r} m" for r in range(1, 7)] + [f"safety {sectors.safety_m:.2f} m"],
            show_labels=False,
            draw_order=0.0,
        ),
        static=True,
    )
    rec.log(
        TD_ROBOT,
        rr.LineStrips2D(
            _robot_outline(), radii=ui_radius(1.5), colors=ROBOT_RGB, labels="robot", draw_order=1.0
        ),
        static=True,
    )
    log_scene_static(rec, cameras, sectors)
