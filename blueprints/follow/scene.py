"""The follower's 3-D view: the robot, both pan/tilt cameras as pinholes turned by their measured
pan and tilt, the laser's scan and sectors in its plane, the target and the truth (robot frame,
m, z up).

Each camera's `Transform3D` (its mount, and the step's pan and tilt) and `Pinhole` (static) sit
on `follow/<camera>` itself, so its image is drawn in its frustum. The scan is logged at z = 0
under `follow/3d/scan`, which a static translation lifts to the laser's height.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
from tracklens.blueprints.archetypes import CLEAR
from tracklens.blueprints.follow.paths import (
    ROOT,
    SCAN_PLANE,
    SCENE_LASER,
    SCENE_ROBOT,
    SCENE_SECTORS,
    SCENE_TARGET,
    SCENE_TRUTH,
    camera_root,
)
from tracklens.blueprints.follow.style import (
    CAMERA_RGB,
    CLEAR_RGB,
    ESTIMATE_RGB,
    LASER_RGB,
    NEAR_RGB,
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    ROBOT_RGB,
    TOPDOWN_RANGE_M,
    TRUTH_RGB,
    sector_bounds,
    sector_wedge,
)
from tracklens.blueprints.follow.views import CameraLayout, LaserView, SectorLayout
from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.scene import (
    camera_transform,
    on_plane,
    pan_tilt_rotation,
    pinhole,
    robot_box,
)
from tracklens.pipelines.follow.result import FollowStepResult

if TYPE_CHECKING:
    from tracklens.blueprints.follow.views import FollowTruthView

ROBOT_HEIGHT_M = 0.45
TARGET_RADIUS_M = 0.15  # a person's body, drawn on the ground


def log_scene_static(
    rec: Recorder, cameras: tuple[CameraLayout, ...], sectors: SectorLayout
) -> None:
    """The frame's axes, the robot, the scan plane's height, the styles and each camera's
    pinhole, all static (the cameras' poses change: they are logged per step)."""
    rec.log(ROOT, rr.ViewCoordinates.FLU, static=True)
    rec.log(
        SCENE_ROBOT,
        robot_box(ROBOT_HALF_LENGTH_M, ROBOT_HALF_WIDTH_M, ROBOT_HEIGHT_M, ROBOT_RGB),
        static=True,
    )
    rec.log(SCAN_PLANE, rr.Transform3D(translation=(0.0, 0.0, sectors.height_m)), static=True)
    rec.log(SCENE_LASER, rr.Points3D.from_fields(radii=0.02, colors=LASER_RGB), static=True)
    rec.log(
        SCENE_TARGET,
        rr.Points3D.from_fields(radii=TARGET_RADIUS_M, colors=ESTIMATE_RGB, show_labels=False),
        static=True,
    )
    rec.log(
        SCENE_TRUTH,
        rr.Points3D.from_fields(radii=0.5 * TARGET_RADIUS_M, colors=TRUTH_RGB, show_labels=False),
        static=True,
    )
    for camera in cameras:
        if camera.intrinsics is not None:
            rgb = CAMERA_RGB.get(camera.camera_id)
            rec.log(camera_root(camera.camera_id), pinhole(camera.intrinsics, rgb), static=True)


def camera_pose(camera: CameraLayout, pan: float, tilt: float) -> rr.Transform3D:
    """A pan/tilt camera's pose on the robot at this pan and tilt (rad)."""
    return camera_transform(
        pan_tilt_rotation(pan, tilt), np.array([camera.x_m, camera.y_m, camera.z_m])
    )


def log_scene_frame(
    rec: Recorder,
    result: FollowStepResult,
    laser: LaserView | None,
    truth: FollowTruthView | None,
    cameras: dict[str, CameraLayout],
    sectors: SectorLayout,
) -> None:
    """One step's camera poses, scan, sectors, target estimate and truth."""
    for view in result.cameras:
        camera = cameras.get(view.camera_id)
        if camera is not None:
            rec.log(camera_root(view.camera_id), camera_pose(camera, view.pan, view.tilt))
    if laser is None or len(laser.points) == 0:
        rec.log(SCENE_LASER, CLEAR)
    else:
        rec.log(SCENE_LASER, rr.Points3D(on_plane(laser.points)))
    _log_sectors(rec, result, sectors)
    target = _target_xy(result)
    if target is None:
        rec.log(SCENE_TARGET, CLEAR)
    else:
        rec.log(SCENE_TARGET, rr.Points3D(on_plane(np.array([target])), labels="target"))
    if truth is None:
        rec.log(SCENE_TRUTH, CLEAR)
    else:
        d, b = truth.target_distance_m, truth.target_bearing_rad
        rec.log(
            SCENE_TRUTH,
            rr.Points3D([(d * math.cos(b), d * math.sin(b), 0.0)], labels="target truth"),
        )


def _log_sectors(rec: Recorder, result: FollowStepResult, layout: SectorLayout) -> None:
    s = result.sectors
    if s is None:
        rec.log(SCENE_SECTORS, CLEAR)
        return
    strips, colors = [], []
    for name, (lo, hi) in sector_bounds(layout).items():
        m = getattr(s, f"{name}_m")
        r = min(m, TOPDOWN_RANGE_M) if math.isfinite(m) else TOPDOWN_RANGE_M
        strips.append(on_plane(sector_wedge(lo, hi, r)))
        colors.append(NEAR_RGB if m < layout.safety_m else CLEAR_RGB)
    rec.log(SCENE_SECTORS, rr.LineStrips3D(strips, colors=colors))


def _target_xy(result: FollowStepResult) -> tuple[float, float] | None:
    """The triangulated target, else the distance along the steering angle (as the top-down)."""
    if result.target_xy is not None:
        return float(result.target_xy[0]), float(result.target_xy[1])
    if result.distance_m is not None and result.steering_angle is not None:
        d, phi = result.distance_m, result.steering_angle
        return d * math.cos(phi), d * math.sin(phi)
    return None
