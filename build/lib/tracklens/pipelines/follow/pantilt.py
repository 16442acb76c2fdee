"""Each pan/tilt camera keeps the target centred: the 14 regions, paper 2 section 2.3.

The paper's figure 5 is lost. Our geometry (DESIGN.md's reading), for a W x H image:
five columns, the outer two `outer_fraction` * W wide each (default 1/5), the inner three
sharing the rest equally; three rows of H/3. Numbered (u right, v down):

        +----+----+----+----+----+
        |  9 |  1 |  2 |  3 | 12 |
        +----+----+----+----+----+
        | 10 |  8 |  0 |  4 | 13 |        0: the dead zone (no move)
        +----+----+----+----+----+
        | 11 |  7 |  6 |  5 | 14 |
        +----+----+----+----+----+

Regions 1-8 (the inner ring, clockwise from the top left): 7 degrees of pan towards the target
when its column is not the centre one, 5.4 degrees of tilt when its row is not the middle one.
Regions 9-14 (the outer columns): the paper's "sharper" 12 degrees of pan, and the row's tilt
step. Pan left and tilt up are positive: a target left of centre pans left, above tilts up.
A point on a boundary belongs to the region nearer the centre.

A step is taken from the measured angle, once the camera has reached its last command (within
`settle_tol_deg`): the paper's discrete moves, which never pile up on a camera still slewing.

Shared tilt (the paper: "both cameras are forced to the same angle in the vertical axis"):
one tilt command for both, the mean measured tilt plus the step of the row of the mean
centroid row of the cameras that see the target, clipped to both cameras' limits.

Failover (figure 6): a camera that lost the target while the other sees it is forced to the
other's angle negated (mirror) when the target is ahead, |angle| <= `ahead_deg`, and to the
same angle when it is off to a side. The other's "angle" is the azimuth of its centroid (pan
plus the centroid's angle off the axis): its pan once the target is centred, and still right
while it is not (a target entering at the edge of the view). The threshold: a target on the
centre line at d metres puts the cameras at -+atan(0.175 / d): 8.3 degrees at the 1.2 m
following distance, 12.3 at the 0.8 m stop; 15 degrees keeps every such target "ahead" down
to 0.65 m. Farther off the line
the rule is only approximate (a target 0.2 m left at 1.2 m: left camera 1.2 degrees, right
17.4), so, beyond the paper, when the target's range was triangulated within the last
`range_memory_s`, the lost camera is pointed at the point of the seeing camera's ray at that
range (`forced_pan_at_range`): exact while the range holds. The paper's rule is the fallback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracklens.pipelines.ranges import ranged

# Region -> (pan direction, tilt direction, outer): +1 left/up, -1 right/down.
REGION_DIRECTIONS: dict[int, tuple[int, int, bool]] = {
    0: (0, 0, False),
    1: (1, 1, False),
    2: (0, 1, False),
    3: (-1, 1, False),
    4: (-1, 0, False),
    5: (-1, -1, False),
    6: (0, -1, False),
    7: (1, -1, False),
    8: (1, 0, False),
    9: (1, 1, True),
    10: (1, 0, True),
    11: (1, -1, True),
    12: (-1, 1, True),
    13: (-1, 0, True),
    14: (-1, -1, True),
}
_INNER = {
    (-1, -1): 1,
    (0, -1): 2,
    (1, -1): 3,
    (1, 0): 4,
    (1, 1): 5,
    (0, 1): 6,
    (-1, 1): 7,
    (-1, 0): 8,
}


@dataclass(frozen=True)
class PanTiltConfig:
    inner_pan_step_deg: float = ranged(7.0, gt=0)  # regions 1-8
    outer_pan_step_deg: float = ranged(12.0, gt=0)  # regions 9-14
    tilt_step_deg: float = ranged(5.4, gt=0)  # top and bottom rows
    # width of each outer column, of the image width
    outer_fraction: float = ranged(0.2, gt=0, lt=0.5)
    settle_tol_deg: float = 1.0  # a new step only once within this of the last command
    ahead_deg: float = 15.0  # failover: mirror when the seeing camera's |pan| is within this
    range_memory_s: float = 1.0  # failover by the last triangulated range while this recent


@dataclass(frozen=True)
class Limits:
    pan_min: float  # rad
    pan_max: float
    tilt_min: float
    tilt_max: float


def column_row(
    u: float, v: float, width: int, height: int, outer_fraction: float
) -> tuple[int, int]:
    """Column -2..2 (left to right) and row -1..1 (top to bottom) of a pixel."""
    outer = outer_fraction * width
    inner = (width - 2.0 * outer) / 3.0
    if u < outer:
        col = -2
    elif u > width - outer:
        col = 2
    elif u < outer + inner:
        col = -1
    elif u > width - outer - inner:
        col = 1
    else:
        col = 0
    row = -1 if v < height / 3.0 else (1 if v > 2.0 * height / 3.0 else 0)
    return col, row


def grid_region(u: float, v: float, width: int, height: int, outer_fraction: float = 0.2) -> int:
    """The region 0-14 of the centroid (u, v); 0 is the dead zone."""
    col, row = column_row(u, v, width, height, outer_fraction)
    if col == -2:
        return 10 + row
    if col == 2:
        return 13 + row
    if col == 0 and row == 0:
        return 0
    return _INNER[(col, row)]


def region_step(region: int, config: PanTiltConfig) -> tuple[float, float]:
    """(pan, tilt) step in radians for a region."""
    pan_dir, tilt_dir, outer = REGION_DIRECTIONS[region]
    pan = config.outer_pan_step_deg if outer else config.inner_pan_step_deg
    return math.radians(pan) * pan_dir, math.radians(config.tilt_step_deg) * tilt_dir


def row_tilt_step(v: float, height: int, config: PanTiltConfig) -> float:
    row = -1 if v < height / 3.0 else (1 if v > 2.0 * height / 3.0 else 0)
    return -row * math.radians(config.tilt_step_deg)


def clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


def pan_command(
    measured_pan: float,
    last_command: float | None,
    region: int,
    limits: Limits,
    config: PanTiltConfig,
) -> float:
    """Where a camera that sees the target is told to pan."""
    if last_command is not None and abs(measured_pan - last_command) > math.radians(
        config.settle_tol_deg
    ):
        return clip(last_command, limits.pan_min, limits.pan_max)  # still slewing: let it arrive
    if region == 0:
        base = measured_pan if last_command is None else last_command
        return clip(base, limits.pan_min, limits.pan_max)
    step, _ = region_step(region, config)
    return clip(measured_pan + step, limits.pan_min, limits.pan_max)


def shared_tilt_command(
    measured_tilts: list[float],
    last_command: float | None,
    centroid_rows: list[float],
    height: int,
    limits: list[Limits],
    config: PanTiltConfig,
) -> float:
    """The one tilt both cameras are told (see the module docstring)."""
    lo = max(lim.tilt_min for lim in limits)
    hi = min(lim.tilt_max for lim in limits)
    base = sum(measured_tilts) / len(measured_tilts)
    tol = math.radians(config.settle_tol_deg)
    if last_command is not None and any(abs(t - last_command) > tol for t in measured_tilts):
        return clip(last_command, lo, hi)
    if not centroid_rows:
        return clip(base if last_command is None else last_command, lo, hi)
    step = row_tilt_step(sum(centroid_rows) / len(centroid_rows), height, config)
    if step == 0.0 and last_command is not None:
        return clip(last_command, lo, hi)
    return clip(base + step, lo, hi)


def failover_pan(seeing_pan: float, limits: Limits, config: PanTiltConfig) -> tuple[float, str]:
    """The pan forced on the camera that lost the target, and "mirror" or "same" (figure 6)."""
    if abs(seeing_pan) <= math.radians(config.ahead_deg):
        return clip(-seeing_pan, limits.pan_min, limits.pan_max), "mirror"
    return clip(seeing_pan, limits.pan_min, limits.pan_max), "same"


def forced_pan_at_range(
    seeing_azimuth: float,
    seeing_xy: tuple[float, float],
    lost_xy: tuple[float, float],
    range_m: float,
    limits: Limits,
) -> float:
    """Beyond the paper: the pan that points the lost camera (mounted at lost_xy, robot frame)
    at the point range_m along the seeing camera's ray (azimuth seeing_azimuth from seeing_xy)."""
    x = seeing_xy[0] + range_m * math.cos(seeing_azimuth)
    y = seeing_xy[1] + range_m * math.sin(seeing_azimuth)
    return clip(math.atan2(y - lost_xy[1], x - lost_xy[0]), limits.pan_min, limits.pan_max)
