"""How the follower's views look: colours, region classes, sizes, and the shapes drawn (the
14-region grid, the laser's sector wedges, the command arrow)."""

from __future__ import annotations

import math

import numpy as np
from tracklens.blueprints.follow.views import SectorLayout

# Region classes (the SegmentationImage's values).
CLASS_BACKGROUND = 0
CLASS_REGION = 1
CLASS_MOTION = 2

# Colours.
REGION_RGB = (255, 0, 200)
MOTION_RGB = (0, 170, 255)
CELL_RGB = (200, 200, 200)
ACTIVE_RGB = (255, 220, 0)
DEAD_ZONE_RGB = (120, 220, 120)
CENTROID_RGB = (255, 255, 255)  # white: readable on a target of any colour
ROBOT_RGB = (220, 220, 220)
GRID_RGB = (90, 90, 90)
SAFETY_RGB = (200, 120, 0)
LASER_RGB = (170, 170, 255)
CLEAR_RGB = (40, 200, 90)
NEAR_RGB = (240, 50, 50)
COMMAND_RGB = (255, 230, 0)
STOP_RGB = (255, 60, 60)
ESTIMATE_RGB = (255, 140, 0)
TRUTH_RGB = (0, 200, 80)
CAMERA_RGB = {"left": (80, 200, 230), "right": (230, 120, 80)}

TOPDOWN_RANGE_M = 6.0
ROBOT_HALF_LENGTH_M = 0.275
ROBOT_HALF_WIDTH_M = 0.20
AXIS_LENGTH_M = 2.0  # drawn length of a camera's optical axis in the top-down view

# The 14 regions. The pipeline's geometry (pipelines/follow/pantilt.py, drawn here without
# importing it): an outer column each side 1/5 of the width, the inner 3x3 in between; rows in
# thirds of the height. Regions: 0 the centre (dead zone), 1-8 the inner ring clockwise from the
# top left, 9-11 the left outer column top to bottom, 12-14 the right one.
#
#     |  9 |  1 |  2 |  3 | 12 |
#     | 10 |  8 |  0 |  4 | 13 |
#     | 11 |  7 |  6 |  5 | 14 |
GRID_COLUMNS = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
GRID_ROWS = (0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0)
# Inner ring (column, row) of regions 1..8.
_INNER_ORDER = ((0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def grid_cells(width: int, height: int) -> dict[int, tuple[float, float, float, float]]:
    """Each region's (u0, v0, u1, v1) in pixels: 0 (dead zone) and 1..14."""
    xs = [f * width for f in GRID_COLUMNS]
    ys = [f * height for f in GRID_ROWS]
    cells = {0: (xs[2], ys[1], xs[3], ys[2])}
    for n, (c, r) in enumerate(_INNER_ORDER, start=1):
        cells[n] = (xs[1 + c], ys[r], xs[2 + c], ys[r + 1])
    for r in range(3):
        cells[9 + r] = (xs[0], ys[r], xs[1], ys[r + 1])
        cells[12 + r] = (xs[4], ys[r], xs[5], ys[r + 1])
    return cells


def grid_region_of(u: float, v: float, width: int, height: int) -> int:
    """The region (0..14) the pixel (u, v) falls in, by `grid_cells` (inside a cell: the
    pipeline puts a point on a boundary in the region nearer the centre)."""
    for region, (u0, v0, u1, v1) in grid_cells(width, height).items():
        if u0 <= u <= u1 and v0 <= v <= v1:
            return region
    return 0


def sector_wedge(lo_deg: float, hi_deg: float, radius: float, n: int = 16) -> np.ndarray:
    """Closed robot-frame polygon of a wedge from the origin between two angles (left +)."""
    a = np.radians(np.linspace(lo_deg, hi_deg, n))
    arc = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    return np.vstack([[0.0, 0.0], arc, [0.0, 0.0]])


def sector_bounds(layout: SectorLayout) -> dict[str, tuple[float, float]]:
    return {"front": layout.front_deg, "left": layout.left_deg, "right": layout.right_deg}


def command_vector(linear: float, angular: float, horizon_s: float = 1.0) -> np.ndarray:
    """Robot-frame vector of the commanded velocity: `horizon_s` of travel, turned by half the
    heading change over that time (the chord of the arc the robot would drive)."""
    a = 0.5 * angular * horizon_s
    d = linear * horizon_s
    return np.array([d * math.cos(a), d * math.sin(a)])
