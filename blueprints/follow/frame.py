"""One control step as archetypes, with a Clear for whatever the step does not have."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rerun as rr
from tracklens.blueprints.archetypes import CLEAR, log_segmentation, scalar_or_clear, ui_radius
from tracklens.blueprints.common import topdown
from tracklens.blueprints.follow.paths import (
    CLEARANCE,
    DISTANCE,
    EVENTS,
    PAN,
    SECTORS,
    SPEED,
    STEERING,
    TD_CAMERAS,
    TD_COMMAND,
    TD_LASER,
    TD_SECTORS,
    TD_TARGET,
    TD_TRUTH,
    TILT,
    centroid_entity,
    grid_entity,
    image_entity,
    region_entity,
)
from tracklens.blueprints.follow.scene import log_scene_frame
from tracklens.blueprints.follow.style import (
    ACTIVE_RGB,
    AXIS_LENGTH_M,
    CAMERA_RGB,
    CELL_RGB,
    CLASS_BACKGROUND,
    CLASS_MOTION,
    CLASS_REGION,
    CLEAR_RGB,
    COMMAND_RGB,
    DEAD_ZONE_RGB,
    NEAR_RGB,
    STOP_RGB,
    TOPDOWN_RANGE_M,
    command_vector,
    grid_cells,
    sector_bounds,
    sector_wedge,
)
from tracklens.blueprints.follow.views import (
    DEFAULT_SECTORS,
    CameraLayout,
    FollowTruthView,
    LaserView,
    SectorLayout,
)
from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.video import FrameLogger
from tracklens.pipelines.follow.result import CameraView, FollowStepResult

_GRID_CACHE: dict[tuple[int, int], dict[int, tuple[float, float, float, float]]] = {}


def region_classes(view: CameraView, motion: np.ndarray | None) -> np.ndarray | None:
    """The SegmentationImage of one camera: motion (2) under the grown region (1)."""
    region = view.region
    if region is None and motion is None:
        return None
    out = None
    if motion is not None:
        out = np.where(np.asarray(motion, bool), CLASS_MOTION, CLASS_BACKGROUND).astype(np.uint8)
    if region is not None:
        r = np.asarray(region, bool)
        out = np.zeros(r.shape, np.uint8) if out is None or out.shape != r.shape else out
        out[r] = CLASS_REGION
    return out


def _deg(rad: float) -> float:
    return math.degrees(rad)


def _cells_for(width: int, height: int) -> dict[int, tuple[float, float, float, float]]:
    key = (width, height)
    if key not in _GRID_CACHE:
        _GRID_CACHE[key] = grid_cells(width, height)
    return _GRID_CACHE[key]


def _log_grid(rec: Recorder, view: CameraView, width: int, height: int) -> None:
    cells = _cells_for(width, height)
    ids = sorted(cells)
    mins = np.array([cells[i][:2] for i in ids], np.float32)
    sizes = np.array([(cells[i][2] - cells[i][0], cells[i][3] - cells[i][1]) for i in ids])
    lit = view.grid_region if view.detected else None
    colors = []
    radii = []
    labels = []
    for i in ids:
        if i == lit:
            colors.append(ACTIVE_RGB)
            radii.append(ui_radius(3.0))
        elif i == 0:
            colors.append(DEAD_ZONE_RGB)
            radii.append(ui_radius(1.0))
        else:
            colors.append(CELL_RGB)
            radii.append(ui_radius(0.75))
        labels.append("dead zone" if i == 0 else f"region {i}")
    if lit is not None:
        dpan = _deg(view.pan_command - view.pan)
        dtilt = _deg(view.tilt_command - view.tilt)
        forced = " (forced by the other camera)" if view.forced else ""
        labels[ids.index(lit)] = f"region {lit}: pan {dpan:+.1f}, tilt {dtilt:+.1f} deg{forced}"
    rec.log(
        grid_entity(view.camera_id),
        rr.Boxes2D(mins=mins, sizes=sizes, colors=colors, radii=radii, labels=labels),
    )
    if view.centroid is None:
        rec.log(centroid_entity(view.camera_id), CLEAR)
    else:
        u, v = view.centroid
        rec.log(
            centroid_entity(view.camera_id),
            rr.Points2D([(u, v)], labels=f"mass centre ({u:.0f}, {v:.0f}), {view.pixels} px"),
        )


def _log_camera(
    rec: Recorder,
    view: CameraView,
    image_bgr: np.ndarray | None,
    motion: np.ndarray | None,
    layout: CameraLayout | None,
    frames: FrameLogger,
) -> None:
    cid = view.camera_id
    frames.log(rec, image_entity(cid), image_bgr)
    log_segmentation(rec, region_entity(cid), region_classes(view, motion))
    if image_bgr is not None:
        h, w = image_bgr.shape[:2]
    elif view.region is not None:
        h, w = view.region.shape[:2]
    elif layout is not None:
        h, w = layout.height, layout.width
    else:
        rec.log(grid_entity(cid), CLEAR)
        rec.log(centroid_entity(cid), CLEAR)
        return
    _log_grid(rec, view, w, h)


def _log_topdown(
    rec: Recorder,
    result: FollowStepResult,
    laser: LaserView | None,
    truth: FollowTruthView | None,
    cameras: dict[str, CameraLayout],
    layout: SectorLayout,
) -> None:
    if laser is None or len(laser.points) == 0:
        rec.log(TD_LASER, CLEAR)
    else:
        rec.log(TD_LASER, rr.Points2D(topdown(np.asarray(laser.points, np.float64))))

    s = result.sectors
    if s is None:
        rec.log(TD_SECTORS, CLEAR)
    else:
        strips, colors, labels = [], [], []
        for name, (lo, hi) in sector_bounds(layout).items():
            m = getattr(s, f"{name}_m")
            r = min(m, TOPDOWN_RANGE_M) if math.isfinite(m) else TOPDOWN_RANGE_M
            near = m < layout.safety_m
            strips.append(topdown(sector_wedge(lo, hi, r)))
            colors.append(NEAR_RGB if near else CLEAR_RGB)
            state = f"within {layout.safety_m * 100:.0f} cm" if near else "clear"
            labels.append(f"{name} {m:.2f} m ({state})")
        rec.log(TD_SECTORS, rr.LineStrips2D(strips, colors=colors, labels=labels))

    axes, axis_colors, axis_labels = [], [], []
    for view in result.cameras:
        cam = cameras.get(view.camera_id)
        origin = np.array([0.0 if cam is None else cam.x_m, 0.0 if cam is None else cam.y_m])
        end = origin + AXIS_LENGTH_M * np.array([math.cos(view.pan), math.sin(view.pan)])
        axes.append(topdown(np.vstack([origin, end])))
        axis_colors.append(CAMERA_RGB.get(view.camera_id, (200, 200, 200)))
        seen = "sees the target" if view.detected else "no target"
        axis_labels.append(f"{view.camera_id} pan {_deg(view.pan):+.1f} deg, {seen}")
    if axes:
        rec.log(TD_CAMERAS, rr.LineStrips2D(axes, colors=axis_colors, labels=axis_labels))
    else:
        rec.log(TD_CAMERAS, CLEAR)

    moving = abs(result.linear) > 1e-9 or abs(result.angular) > 1e-9
    vec = command_vector(result.linear, result.angular)
    label = f"{result.state}: v {result.linear:.2f} m/s, w {result.angular:+.2f} rad/s"
    if result.rule is not None:
        label += f", rule {result.rule}"
    rec.log(
        TD_COMMAND,
        rr.Arrows2D(
            origins=[[0.0, 0.0]],
            vectors=topdown(vec[None, :]),
            colors=COMMAND_RGB if moving else STOP_RGB,
            labels=label,
        ),
    )

    if result.target_xy is not None:  # the two pans' rays triangulated
        p = np.array([result.target_xy], dtype=np.float64)
        d = float(np.hypot(*p[0]))
        rec.log(TD_TARGET, rr.Points2D(topdown(p), labels=f"target triangulated {d:.2f} m"))
    elif result.distance_m is not None and result.steering_angle is not None:
        d, phi = result.distance_m, result.steering_angle
        p = np.array([[d * math.cos(phi), d * math.sin(phi)]])
        rec.log(TD_TARGET, rr.Points2D(topdown(p), labels=f"target estimate {d:.2f} m"))
    else:
        rec.log(TD_TARGET, CLEAR)

    if truth is None:
        rec.log(TD_TRUTH, CLEAR)
    else:
        d, b = truth.target_distance_m, truth.target_bearing_rad
        p = np.array([[d * math.cos(b), d * math.sin(b)]])
        rec.log(TD_TRUTH, rr.Points2D(topdown(p), labels=f"target truth {d:.2f} m"))


def _log_plots(
    rec: Recorder,
    result: FollowStepResult,
    truth: FollowTruthView | None,
    layout: SectorLayout,
) -> None:
    for view in result.cameras:
        scalar_or_clear(rec, f"{PAN}/{view.camera_id}", _deg(view.pan))
        scalar_or_clear(rec, f"{TILT}/{view.camera_id}", _deg(view.tilt))
        # where the region rule points the head next, beside where it is
        scalar_or_clear(rec, f"{PAN}/{view.camera_id}/command", _deg(view.pan_command))
        scalar_or_clear(rec, f"{TILT}/{view.camera_id}/command", _deg(view.tilt_command))
    phi = result.steering_angle
    scalar_or_clear(rec, STEERING, None if phi is None else _deg(phi))
    scalar_or_clear(rec, f"{SPEED}/linear", result.linear)
    scalar_or_clear(rec, f"{SPEED}/angular", result.angular)
    s = result.sectors
    for name in ("front", "left", "right"):
        scalar_or_clear(rec, f"{SECTORS}/{name}", None if s is None else getattr(s, f"{name}_m"))
    scalar_or_clear(rec, f"{SECTORS}/safety", layout.safety_m)
    scalar_or_clear(rec, f"{DISTANCE}/estimate", result.distance_m)
    scalar_or_clear(rec, f"{DISTANCE}/truth", None if truth is None else truth.target_distance_m)
    scalar_or_clear(rec, CLEARANCE, None if truth is None else truth.clearance_m)


WARN_WORDS = ("lost", "stop", "stale", "fail", "collision", "collided")


def event_level(text: str) -> rr.TextLogLevel:
    """TextLog level of an event: losing, stopping, stale inputs, failures are warnings."""
    low = text.lower()
    return rr.TextLogLevel.WARN if any(w in low for w in WARN_WORDS) else rr.TextLogLevel.INFO


def log_frame(
    rec: Recorder,
    result: FollowStepResult,
    images: dict[str, np.ndarray | None],
    laser: LaserView | None = None,
    truth: FollowTruthView | None = None,
    *,
    cameras: tuple[CameraLayout, ...] = (),
    sectors: SectorLayout = DEFAULT_SECTORS,
    extra_events: tuple[str, ...] = (),
    jpeg_quality: int = 80,
    frames: FrameLogger | None = None,
) -> None:
    """Log everything of one step. The caller has set the timelines on `rec` in this thread.

    Encodes the images here (`frames`: the video mode, JPEG at `jpeg_quality` when not given):
    call it from the logging thread (app.outputs.rerun_sink). `images` maps a
    camera id to its BGR frame (None or missing: no frame this step, the image is cleared).
    `cameras` places the optical axes in the top-down view; `sectors` is how the pipeline split
    the laser. The motion mask (colour learning) is drawn on the first camera. `log_static` must
    have been called once on `rec`.
    """
    motion = result.motion_mask
    motion_cam = result.cameras[0].camera_id if result.cameras else None
    layouts = {c.camera_id: c for c in cameras}
    frames = frames or FrameLogger(jpeg_quality=jpeg_quality)
    for view in result.cameras:
        _log_camera(
            rec,
            view,
            images.get(view.camera_id),
            motion if view.camera_id == motion_cam else None,
            layouts.get(view.camera_id),
            frames,
        )
    _log_topdown(rec, result, laser, truth, layouts, sectors)
    log_scene_frame(rec, result, laser, truth, layouts, sectors)
    _log_plots(rec, result, truth, sectors)
    for text in (*result.events, *extra_events):
        rec.log(EVENTS, rr.TextLog(text, level=event_level(text)))


@dataclass(frozen=True)
class FollowFrame:
    """One follower step, as the run hands it to the sink (blueprints.items.FrameItem)."""

    result: FollowStepResult
    images: dict[str, np.ndarray | None]  # BGR per camera id, not to be changed once handed over
    laser: LaserView | None
    truth: FollowTruthView | None
    events: tuple[str, ...]  # the run's own lines for this step (stale stops, camera failures)
    cameras: tuple[CameraLayout, ...]  # the run's camera layouts (static for the run)
    sectors: SectorLayout  # how the run's config splits the laser (static for the run)

    def log_to(self, rec: Recorder, frames: FrameLogger) -> None:
        log_frame(
            rec,
            self.result,
            self.images,
            self.laser,
            self.truth,
            cameras=self.cameras,
            sectors=self.sectors,
            extra_events=self.events,
            frames=frames,
        )
