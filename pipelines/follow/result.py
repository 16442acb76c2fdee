"""What the follower (paper 2) reports for one control step: everything a viewer or a CSV needs.

Angles in radians (pan left positive, tilt up positive); the robot frame is x forward, y left.
Hue in degrees 0..360 and intensity 0..255, as the paper's HSI.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from tracklens.pipelines.compat import StrEnum


class FollowState(StrEnum):
    WAITING = "waiting"  # no target seen yet: the robot stays still (paper section 4)
    FOLLOWING = "following"  # target seen, steering by the pan angle
    AVOIDING = "avoiding"  # an avoidance rule fired: steering away at half speed
    LOST = "lost"  # both cameras lost the target: stopped, searching
    STOPPED = "stopped"  # stopped for a reason other than the target (stale input, fault)


class FollowEvent(StrEnum):
    """What the follower decided at a step (each is told in the step's `events` too)."""

    ACQUIRED = "target acquired"  # first seen: the robot may move
    REACQUIRED = "target reacquired"
    LOST = "target lost"  # neither camera sees it: stop
    STOPPED = "stopped"  # a new reason to stop (the step's `stop` says which)
    RULE_FIRED = "rule fired"  # an avoidance rule began
    RULE_ENDED = "rule ended"  # back on the target's route


class StopKind(StrEnum):
    """Why the robot is stopped; a stop is told once per kind, not every step it lasts."""

    WAITING = "waiting for a target"  # not yet seen: it stays still (paper section 4)
    LOST = "target lost"
    NO_LASER = "no laser scan yet"
    STALE_LASER = "stale laser scan"
    STALE_CAMERAS = "stale camera frames"
    STALE_PAN_TILT = "stale pan/tilt readings"


@dataclass(frozen=True)
class Stop:
    """The step's command is a stop: why, in words the stop command and its event carry."""

    kind: StopKind
    reason: str
    overdue_s: float = 0.0  # a stale input: how far past its limit

    @property
    def stale_input(self) -> bool:
        """An input the robot steers by came too late (a stale stop, counted in the health)."""
        return self.kind in (StopKind.STALE_LASER, StopKind.STALE_CAMERAS, StopKind.STALE_PAN_TILT)


@dataclass(frozen=True)
class Seed:
    """The region growing's seed colour on the H-I plane."""

    hue_deg: float
    intensity: float


@dataclass(frozen=True)
class CameraView:
    """One pan/tilt camera's step: what it saw and where it is told to point."""

    camera_id: str  # "left" or "right"
    detected: bool
    region: np.ndarray | None = field(repr=False)  # bool HxW: the grown region, None if none
    centroid: tuple[float, float] | None  # mass centre of the region (u, v), px
    pixels: int  # region size
    grid_region: int  # 0: centre dead zone or no target; 1-8 inner ring; 9-14 outer columns
    pan: float  # measured angles at this frame
    tilt: float
    pan_command: float  # where the 14-region rule (or the failover) points it next
    tilt_command: float
    forced: bool = False  # the command came from the failover rule, not from this camera


@dataclass(frozen=True)
class LaserSectors:
    """The laser split into front, left and right sectors: how close each sector's nearest
    return comes to the robot's outline, m."""

    front_m: float
    left_m: float
    right_m: float
    # Projections on the robot's y axis of the left and right nearest points (rule 3), m.
    left_lateral_m: float
    right_lateral_m: float


@dataclass(frozen=True)
class FollowStepResult:
    frame: int
    stamp_ns: int
    state: FollowState
    seed: Seed | None  # None until the colour is known
    cameras: tuple[CameraView, ...]  # (left, right)
    motion_mask: np.ndarray | None = field(repr=False)  # bool HxW on frames that looked for motion
    steering_angle: float | None  # phi, the pan angle the robot steers by
    distance_m: float | None  # target distance triangulated from the two pans (beyond the paper)
    sectors: LaserSectors | None
    rule: int | None  # the avoidance rule that fired (1-4), None when none did
    linear: float  # commanded forward velocity, m/s
    angular: float  # commanded turn rate, rad/s
    events: tuple[str, ...] = field(default=())
    # Added by the follower (defaults keep older constructors valid): the triangulated target
    # position (x forward, y left, m, robot frame), None when the two rays did not meet.
    target_xy: tuple[float, float] | None = None
    stop: Stop | None = None  # the robot is stopped (linear and angular are 0), and why
    decisions: tuple[FollowEvent, ...] = field(default=())
