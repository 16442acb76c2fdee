"""Drivers' messages to the pipelines' readings: the one place each conversion is written.

The drivers define what a sensor sends (`drivers.messages`); each pipeline defines what it reads.
A run, an evaluation or a benchmark converts here, so a field added to a message is passed on
once.
"""

from __future__ import annotations

from tracklens.drivers.messages import LaserScan, Odometry, PanTiltState
from tracklens.pipelines.follow.laser import LaserReading
from tracklens.pipelines.follow.pipeline import PanTiltReading
from tracklens.pipelines.odometry import OdometryReading


def odometry_reading(m: Odometry) -> OdometryReading:
    """The base's pose and velocity, for the ball tracker, the follower and the pose drift."""
    return OdometryReading(m.stamp_ns, m.x, m.y, m.theta, m.vx, m.vy, m.omega)


def laser_reading(m: LaserScan) -> LaserReading:
    """A laser scan, for the follower's obstacle sectors."""
    return LaserReading(m.stamp_ns, m.angle_min, m.angle_increment, m.ranges, m.range_max)


def pan_tilt_reading(m: PanTiltState) -> PanTiltReading:
    """A pan/tilt unit's measured angles, for the follower's camera control."""
    return PanTiltReading(m.stamp_ns, m.camera_id, m.pan, m.tilt, m.ok)
