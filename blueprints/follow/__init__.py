"""Rerun views of the follower (paper 2): the layout, and one control step as archetypes.

Entity tree (all under `follow/`, plus `events/follow`):

- `follow/{left,right}` (pixels of that pan/tilt camera): `image` (JPEG), `region`
  (SegmentationImage, classes in the AnnotationContext logged static on `follow`: 1 = the grown
  region, 2 = the motion mask on frames that looked for motion), `grid` (the 14 regions as
  boxes, the cell the region's mass centre falls in lit and labelled with its pan/tilt step),
  `grid/centroid` (the mass centre).
- `follow/topdown` (robot frame in metres, drawn with `blueprints.common.topdown`: forward is up,
  left is left): `grid` (range rings and the 40 cm safety circle, static), `robot` (outline,
  static), `cameras` (each camera's optical axis at its measured pan), `laser` (scan points),
  `sectors` (front, left, right wedges out to their nearest range: green clear, red within the
  safety distance), `command` (the published velocity as an arrow: 1 s of travel, turned by 1 s of
  the turn rate), `target` (the triangulated estimate: `target_xy`, else the
  distance along the steering angle), `truth` (the simulator's target).
- `follow/plots`: `pan/{left,right}`, `tilt/{left,right}`, `steering` (deg, left +),
  `speed/{linear,angular}`, `sectors/{front,left,right,safety}` (m), `distance/{estimate,truth}`,
  `clearance` (m, truth).
- `follow/3d` (the 3-D view, robot frame in metres, z up; `follow` carries the view
  coordinates): `robot` (a box), `scan` (a static translation to the laser's height) with
  `points` (the scan) and `sectors` (the three wedges, coloured as in the top-down view),
  `target` (the estimate, on the ground), `truth`. Each camera's Pinhole (static) and its pose
  (a Transform3D per step: its mount, turned by the measured pan and tilt) sit on
  `follow/{left,right}`, whose images the 3-D view shows in the frusta.
- `events/follow`: TextLog, this pipeline's events (the run's own lines are on `events`).

Modules: `paths` (the entity tree), `views` (what the app hands over besides the pipeline's
result), `style` (colours, sizes, the shapes drawn), `layout` (the blueprint), `static` (logged
once), `frame` (logged per step), `scene` (the 3-D view's static and per-step parts).

What a step does not have (no region, no centroid, no laser, no estimate, no truth) is cleared
with `rr.Clear(recursive=False)` at that frame, every such frame (the sink may drop frames).
"""

from tracklens.blueprints.follow.frame import (
    WARN_WORDS,
    FollowFrame,
    event_level,
    log_frame,
    region_classes,
)
from tracklens.blueprints.follow.layout import (
    blueprint,
    follow_view,
)
from tracklens.blueprints.follow.paths import (
    CAMERA_IDS,
    CLEARANCE,
    DISTANCE,
    EVENTS,
    PAN,
    PLOTS,
    ROOT,
    SCAN_PLANE,
    SCENE,
    SCENE_LASER,
    SCENE_ROBOT,
    SCENE_SECTORS,
    SCENE_TARGET,
    SCENE_TRUTH,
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
    TOPDOWN,
    camera_root,
    centroid_entity,
    grid_entity,
    image_entity,
    region_entity,
)
from tracklens.blueprints.follow.static import (
    log_static,
)
from tracklens.blueprints.follow.style import (
    ACTIVE_RGB,
    AXIS_LENGTH_M,
    CAMERA_RGB,
    CELL_RGB,
    CENTROID_RGB,
    CLASS_BACKGROUND,
    CLASS_MOTION,
    CLASS_REGION,
    CLEAR_RGB,
    COMMAND_RGB,
    DEAD_ZONE_RGB,
    ESTIMATE_RGB,
    GRID_COLUMNS,
    GRID_RGB,
    GRID_ROWS,
    LASER_RGB,
    MOTION_RGB,
    NEAR_RGB,
    REGION_RGB,
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    ROBOT_RGB,
    SAFETY_RGB,
    STOP_RGB,
    TOPDOWN_RANGE_M,
    TRUTH_RGB,
    command_vector,
    grid_cells,
    grid_region_of,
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

__all__ = [
    "ACTIVE_RGB",
    "AXIS_LENGTH_M",
    "CAMERA_IDS",
    "CAMERA_RGB",
    "CELL_RGB",
    "CENTROID_RGB",
    "CLASS_BACKGROUND",
    "CLASS_MOTION",
    "CLASS_REGION",
    "CLEARANCE",
    "CLEAR_RGB",
    "COMMAND_RGB",
    "DEAD_ZONE_RGB",
    "DEFAULT_SECTORS",
    "DISTANCE",
    "ESTIMATE_RGB",
    "EVENTS",
    "GRID_COLUMNS",
    "GRID_RGB",
    "GRID_ROWS",
    "LASER_RGB",
    "MOTION_RGB",
    "NEAR_RGB",
    "PAN",
    "PLOTS",
    "REGION_RGB",
    "ROBOT_HALF_LENGTH_M",
    "ROBOT_HALF_WIDTH_M",
    "ROBOT_RGB",
    "ROOT",
    "SAFETY_RGB",
    "SCAN_PLANE",
    "SCENE",
    "SCENE_LASER",
    "SCENE_ROBOT",
    "SCENE_SECTORS",
    "SCENE_TARGET",
    "SCENE_TRUTH",
    "SECTORS",
    "SPEED",
    "STEERING",
    "STOP_RGB",
    "TD_CAMERAS",
    "TD_COMMAND",
    "TD_GRID",
    "TD_LASER",
    "TD_ROBOT",
    "TD_SECTORS",
    "TD_TARGET",
    "TD_TRUTH",
    "TILT",
    "TOPDOWN",
    "TOPDOWN_RANGE_M",
    "TRUTH_RGB",
    "WARN_WORDS",
    "CameraLayout",
    "FollowFrame",
    "FollowTruthView",
    "LaserView",
    "SectorLayout",
    "blueprint",
    "camera_root",
    "centroid_entity",
    "command_vector",
    "event_level",
    "follow_view",
    "grid_cells",
    "grid_entity",
    "grid_region_of",
    "image_entity",
    "log_frame",
    "log_static",
    "region_classes",
    "region_entity",
    "sector_bounds",
    "sector_wedge",
]
