"""Rerun views of the ball tracker (paper 1): the layout, and one frame's results as archetypes.

Entity tree (all under `ball/`, plus `events/ball`):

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
  chi-square(2) 2.5% and 97.5% quantiles, two series), `model_probability/{cv,manoeuvre}` (the
  IMM's P(model) under `[ball.tracker] model = "imm"`; cleared under the CV tracker),
  `turn_command` (rad/s, left positive: the turn towards the ball, `BallFrameResult.turn_rate`,
  which a run on a robot sends unless its inputs are stale).
- `events/ball`: TextLog, this pipeline's events (the run's own lines are on `events`).

- `ball/3d` (the 3-D view, robot frame in metres, z up; `ball` carries the view coordinates):
  `robot` (a box), `footprint` (the camera's ground footprint), `measurement` (at its measured
  height), `ball_plane` (a static translation to the ball radius) with `track` (the ball, and
  1 s of velocity), `covariance` (the track's 2-sigma Ellipsoids3D, a thin disc: the track has
  no height), `truth`, and in a team `fused`. The camera's pose (a static Transform3D from the
  camera config: mount height and pitch) and its Pinhole sit on `ball/camera`, whose image the
  3-D view shows in the frustum (lens distortion is not drawn).

Modules: `paths` (the entity tree), `style` (colours, sizes, the ACD chart), `layout` (the
blueprint), `static` (logged once), `frame` (logged per frame), `scene` (the 3-D view's static
and per-frame parts), `footprint` (the camera's ground footprint).

Whatever a frame does not have (no ACD run, no detection, no track, no truth) is cleared with
`rr.Clear(recursive=False)` at that frame, so nothing from frame N shows at frame N+1 unless it is
still true. Clears are logged every such frame (not only on change): the sink may drop frames.
"""

from tracklens.blueprints.archetypes import encode_jpeg
from tracklens.blueprints.ball.footprint import camera_footprint
from tracklens.blueprints.ball.frame import (
    BallFrame,
    BallTruthView,
    event_level,
    log_frame,
    mask_classes,
)
from tracklens.blueprints.ball.layout import (
    ball_view,
    blueprint,
)
from tracklens.blueprints.ball.paths import (
    ACD,
    ACD_AXIS,
    ACD_CHOSEN,
    ACD_SCORES,
    BALL_PLANE,
    BEARING,
    CAMERA,
    CAMERA_TRUTH,
    CHOSEN,
    CONTOURS,
    DETECTION,
    DISTANCE,
    ENCLOSING,
    EVENTS,
    IMAGE,
    INNOVATION,
    MASK,
    MODEL_PROBABILITY,
    NIS,
    NIS_BOUNDS,
    PLOTS,
    ROOT,
    SCENE,
    SCENE_COVARIANCE,
    SCENE_FOOTPRINT,
    SCENE_FUSED,
    SCENE_MEASUREMENT,
    SCENE_ROBOT,
    SCENE_TRACK,
    SCENE_TRUTH,
    TD_COVARIANCE,
    TD_FOOTPRINT,
    TD_GRID,
    TD_MEASUREMENT,
    TD_ROBOT,
    TD_TRACK,
    TD_TRUTH,
    TOPDOWN,
    TURN_COMMAND,
)
from tracklens.blueprints.ball.static import log_static
from tracklens.blueprints.ball.style import (
    ACD_BAR_SCALE,
    ACD_GRID_SCORES,
    BALL_RADIUS_M,
    BOUND_RGB,
    CHOSEN_RGB,
    CLASS_BACKGROUND,
    CLASS_BALL,
    CLASS_FOREGROUND,
    COASTING_RGB,
    DETECTION_RGB,
    DRAW_ORDER,
    FOOTPRINT_RGB,
    GRID_RGB,
    MEASUREMENT_RGB,
    N_SIGMA,
    N_SIGMA_MASS,
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    ROBOT_RGB,
    TOPDOWN_RANGE_M,
    TRACK_RGB,
    TRUTH_RGB,
    acd_bar_height,
    acd_bars,
)

__all__ = [
    "ACD",
    "ACD_AXIS",
    "ACD_BAR_SCALE",
    "ACD_CHOSEN",
    "ACD_GRID_SCORES",
    "ACD_SCORES",
    "BALL_PLANE",
    "BALL_RADIUS_M",
    "BEARING",
    "BOUND_RGB",
    "CAMERA",
    "CAMERA_TRUTH",
    "CHOSEN",
    "CHOSEN_RGB",
    "CLASS_BACKGROUND",
    "CLASS_BALL",
    "CLASS_FOREGROUND",
    "COASTING_RGB",
    "CONTOURS",
    "DETECTION",
    "DETECTION_RGB",
    "DISTANCE",
    "DRAW_ORDER",
    "ENCLOSING",
    "EVENTS",
    "FOOTPRINT_RGB",
    "GRID_RGB",
    "IMAGE",
    "INNOVATION",
    "MASK",
    "MEASUREMENT_RGB",
    "MODEL_PROBABILITY",
    "NIS",
    "NIS_BOUNDS",
    "N_SIGMA",
    "N_SIGMA_MASS",
    "PLOTS",
    "ROBOT_HALF_LENGTH_M",
    "ROBOT_HALF_WIDTH_M",
    "ROBOT_RGB",
    "ROOT",
    "SCENE",
    "SCENE_COVARIANCE",
    "SCENE_FOOTPRINT",
    "SCENE_FUSED",
    "SCENE_MEASUREMENT",
    "SCENE_ROBOT",
    "SCENE_TRACK",
    "SCENE_TRUTH",
    "TD_COVARIANCE",
    "TD_FOOTPRINT",
    "TD_GRID",
    "TD_MEASUREMENT",
    "TD_ROBOT",
    "TD_TRACK",
    "TD_TRUTH",
    "TOPDOWN",
    "TOPDOWN_RANGE_M",
    "TRACK_RGB",
    "TRUTH_RGB",
    "TURN_COMMAND",
    "BallFrame",
    "BallTruthView",
    "acd_bar_height",
    "acd_bars",
    "ball_view",
    "blueprint",
    "camera_footprint",
    "encode_jpeg",
    "event_level",
    "log_frame",
    "log_static",
    "mask_classes",
]
