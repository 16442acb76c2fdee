"""The ball's 3-D view: the robot, the camera's pinhole, the measurement, the track and its
covariance ellipsoid, the truth (robot frame, m, z up).

The camera's `Transform3D` and `Pinhole` sit on `ball/camera` itself, so its image is drawn in
the frustum. The track is a ground-plane estimate: it and the truth are logged at z = 0 under
`ball/3d/ball_plane`, which a static translation lifts to the ball's centre.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
from tracklens.blueprints.archetypes import CLEAR
from tracklens.blueprints.ball.footprint import camera_footprint
from tracklens.blueprints.ball.paths import (
    BALL_PLANE,
    CAMERA,
    ROOT,
    SCENE_COVARIANCE,
    SCENE_FOOTPRINT,
    SCENE_MEASUREMENT,
    SCENE_ROBOT,
    SCENE_TRACK,
    SCENE_TRUTH,
)
from tracklens.blueprints.ball.style import (
    COASTING_RGB,
    FOOTPRINT_RGB,
    MEASUREMENT_RGB,
    N_SIGMA,
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    ROBOT_RGB,
    TRACK_RGB,
    TRUTH_RGB,
)
from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.scene import (
    Intrinsics,
    camera_transform,
    covariance_ellipsoid,
    on_plane,
    pinhole,
    robot_box,
)
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.result import BallFrameResult, TrackState

if TYPE_CHECKING:
    from tracklens.blueprints.ball.frame import BallTruthView

ROBOT_HEIGHT_M = 0.5


def log_scene_static(rec: Recorder, camera: PinholeCamera | None, ball_radius_m: float) -> None:
    """The frame's axes, the robot, the ball plane's height and the styles; with `camera`, its
    pose (mount height, pitch), pinhole and ground footprint. All static."""
    rec.log(ROOT, rr.ViewCoordinates.FLU, static=True)
    rec.log(
        SCENE_ROBOT,
        robot_box(ROBOT_HALF_LENGTH_M, ROBOT_HALF_WIDTH_M, ROBOT_HEIGHT_M, ROBOT_RGB),
        static=True,
    )
    rec.log(BALL_PLANE, rr.Transform3D(translation=(0.0, 0.0, ball_radius_m)), static=True)
    # labels on hover only: drawn, the track's and the measurement's sit on each other
    rec.log(
        SCENE_TRACK, rr.Points3D.from_fields(radii=ball_radius_m, show_labels=False), static=True
    )
    rec.log(
        SCENE_TRUTH,
        rr.Points3D.from_fields(radii=0.5 * ball_radius_m, colors=TRUTH_RGB, show_labels=False),
        static=True,
    )
    rec.log(
        SCENE_MEASUREMENT,
        rr.Points3D.from_fields(
            radii=0.5 * ball_radius_m, colors=MEASUREMENT_RGB, show_labels=False
        ),
        static=True,
    )
    if camera is None:
        return
    rec.log(CAMERA, camera_transform(camera.rotation, camera.position), static=True)
    k = Intrinsics(camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy)
    rec.log(CAMERA, pinhole(k), static=True)
    rec.log(
        SCENE_FOOTPRINT,
        rr.LineStrips3D(
            [on_plane(camera_footprint(camera))],
            colors=FOOTPRINT_RGB,
            labels="camera footprint",
            show_labels=False,
        ),
        static=True,
    )


def log_scene_frame(rec: Recorder, result: BallFrameResult, truth: BallTruthView | None) -> None:
    """One frame's measurement (at its measured height), track, 2-sigma ellipsoid and truth."""
    z = result.measurement
    if z is None:
        rec.log(SCENE_MEASUREMENT, CLEAR)
    else:
        height = result.ball_height_m if result.ball_height_m is not None else 0.0
        rec.log(
            SCENE_MEASUREMENT,
            rr.Points3D([(float(z[0]), float(z[1]), height)], labels="measurement"),
        )
    track = result.track
    if track is None:
        rec.log(SCENE_TRACK, CLEAR)
        rec.log(SCENE_COVARIANCE, CLEAR)
    else:
        px, py, vx, vy = (float(a) for a in np.asarray(track.x).reshape(-1)[:4])
        rgb = COASTING_RGB if result.state == TrackState.COASTING else TRACK_RGB
        rec.log(
            SCENE_TRACK,
            rr.Points3D(
                [(px, py, 0.0)],
                colors=rgb,
                labels=f"track {result.state}: {math.hypot(px, py):.2f} m",
            ),
            rr.Arrows3D(origins=[(px, py, 0.0)], vectors=[(vx, vy, 0.0)], colors=rgb),
        )
        rec.log(
            SCENE_COVARIANCE,
            covariance_ellipsoid(
                (px, py),
                np.asarray(track.P)[:2, :2],
                N_SIGMA,
                colors=rgb,
                labels=f"track {N_SIGMA:g}-sigma",
                show_labels=False,
            ),
        )
    if truth is None:
        rec.log(SCENE_TRUTH, CLEAR)
    else:
        rec.log(SCENE_TRUTH, rr.Points3D([(truth.x_m, truth.y_m, 0.0)], labels="truth"))
