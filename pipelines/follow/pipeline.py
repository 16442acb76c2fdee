"""The follower of paper 2, end to end: HSI -> seed -> region growing -> pan/tilt -> steering,
with the laser's four avoidance rules (sections 2.2, 2.3 and 4).

Feed it, in timestamp order, `on_pan_tilt` (each camera's measured angles), `on_laser`,
`on_odometry` (optional: it only tells whether the robot is still, for motion detection), and
`on_frames` with both cameras' images of one instant; each `on_frames` returns the step's
`FollowStepResult`, whose `linear`/`angular` are the velocity command and whose
`cameras[i].pan_command`/`tilt_command` are the pan/tilt commands to publish.

States: WAITING until the target is first seen (the robot stays still, section 4); FOLLOWING;
AVOIDING while a laser rule is in force (half speed); LOST when neither camera sees the target
(stop; keep looking: the seed search runs every frame and, for a colour learned from motion,
motion detection re-arms while the robot and the cameras are still); STOPPED when an input the
robot steers by is stale or missing (laser, cameras; see `FollowConfig`). Never moving before
the target is seen takes precedence over STOPPED.

The rooms: the colour and each camera's region (`colour.py`), the heads' pan/tilt commands and
the steering angle (`pointing.py`), the base's command and the laser's rules (`drive.py`).

Beyond the paper (each said where it is done): the target's range triangulated from the two
pans holds a following distance; a camera that lost the target is pointed along the other's
ray at the last triangulated range when it is recent (else the paper's mirror/same rule); the
steering angle is the triangulated bearing when both cameras see the target, else the mean of
the two cameras' azimuths (a camera without the target counts with its forced pan); the rules
do not fire while the robot holds its distance (v = 0: it is not driving into anything, and a
wall beside a still robot would make it spin away from the target).
"""

from __future__ import annotations

import math

import numpy as np
from tracklens.pipelines.follow.colour import TargetColour
from tracklens.pipelines.follow.config import CameraGeometry, FollowConfig, PanTiltReading
from tracklens.pipelines.follow.drive import Drive, DriveInputs, DriveLimits, Driver
from tracklens.pipelines.follow.hsi import HsiImage, to_hsi
from tracklens.pipelines.follow.laser import LaserReading, SectorSplitter
from tracklens.pipelines.follow.pointing import Heads, Pointing
from tracklens.pipelines.follow.result import FollowState, FollowStepResult, LaserSectors
from tracklens.pipelines.odometry import OdometryReading


class FollowPipeline:
    def __init__(
        self, config: FollowConfig, cameras: tuple[CameraGeometry, CameraGeometry]
    ) -> None:
        if len(cameras) != 2:
            raise ValueError("the follower needs exactly two cameras (left, right)")
        self.config = config
        self.geometry = cameras
        self.colour = TargetColour(config, (cameras[0].camera_id, cameras[1].camera_id))
        self.heads = Heads(cameras, config.pantilt, config.max_range_m)
        self.state = FollowState.WAITING
        self._splitter = SectorSplitter(config.laser)
        limits = DriveLimits(
            config.require_laser,
            config.laser_timeout_s,
            config.camera_timeout_s,
            config.pan_tilt_timeout_s,
            config.avoid_speed_factor,
        )
        self._driver = Driver(limits, config.steering, config.laser)
        self._laser_stamp: int | None = None
        self.sectors: LaserSectors | None = None
        self._odometry: OdometryReading | None = None
        self._last_command = (0.0, 0.0)
        self._last_image_ns: list[int | None] = [None, None]
        self._laser_target: tuple[float, float] | None = None  # the target as the laser sees it
        self._frame = -1

    # --- inputs -----------------------------------------------------------------------------

    def on_pan_tilt(self, reading: PanTiltReading) -> None:
        self.heads.on_reading(reading)

    def on_laser(self, reading: LaserReading) -> LaserSectors:
        self._laser_target = self._target_for_laser(reading)
        self.sectors = self._splitter.sectors(reading, self._laser_target)
        self._laser_stamp = reading.stamp_ns
        return self.sectors

    def on_odometry(self, reading: OdometryReading) -> None:
        self._odometry = reading

    # --- the step ---------------------------------------------------------------------------

    def on_frames(self, stamp_ns: int, images: dict[str, np.ndarray | None]) -> FollowStepResult:
        self._frame += 1
        events: list[str] = []
        hsis: list[HsiImage | None] = []
        for i, g in enumerate(self.geometry):
            image = images.get(g.camera_id)
            if image is not None and self.heads.failed(g.camera_id):
                image = None  # a failed camera's frames are not trusted
            if image is not None and image.shape[:2] != (g.height, g.width):
                raise ValueError(
                    f"camera {g.camera_id}: frame {image.shape[1]}x{image.shape[0]}, "
                    f"expected {g.width}x{g.height}"
                )
            if image is not None:
                self._last_image_ns[i] = stamp_ns
            hsis.append(None if image is None else to_hsi(image))

        lost = self.state is FollowState.LOST
        regions, motion_mask = self.colour.regions(stamp_ns, hsis, self._still(), lost, events)
        pointing = self.heads.point(stamp_ns, regions, events)
        fix = pointing.fix
        drive = self._drive(stamp_ns, any(r is not None for r in regions), pointing)
        events.extend(drive.events)
        self.state = drive.state
        self._last_command = (drive.linear, drive.angular)
        model = self.colour.model
        return FollowStepResult(
            frame=self._frame,
            stamp_ns=stamp_ns,
            state=drive.state,
            seed=None if model is None else model.seed,
            cameras=pointing.views,
            motion_mask=motion_mask,
            steering_angle=pointing.steering_angle,
            distance_m=None if fix is None else fix.distance_m,
            sectors=self.sectors,
            rule=drive.rule,
            linear=drive.linear,
            angular=drive.angular,
            events=tuple(events),
            target_xy=None if fix is None else (fix.x, fix.y),
            stop=drive.stop,
            decisions=drive.decisions,
        )

    def _still(self) -> bool:
        """The robot and both heads are still, so a frame difference is the world's motion."""
        cfg = self.config
        if self._last_command != (0.0, 0.0):
            return False
        o = self._odometry
        if o is not None and (
            math.hypot(o.vx, o.vy) > cfg.still_linear or abs(o.omega) > cfg.still_angular
        ):
            return False
        return self.heads.settled()

    # --- the base ---------------------------------------------------------------------------

    def _drive(self, stamp_ns: int, seen: bool, pointing: Pointing) -> Drive:
        """The base's command and the step's decisions (pipelines.follow.drive)."""
        fix = pointing.fix if pointing.fix is not None else self.heads.recent_fix(stamp_ns)
        distance = None if fix is None else fix.distance_m
        if distance is None and self._laser_target is not None:
            # One camera: no triangulation, but the laser's range along its ray.
            distance = math.hypot(*self._laser_target)
        laser_age = None if self._laser_stamp is None else (stamp_ns - self._laser_stamp) * 1e-9
        camera_age = min(
            math.inf if t is None else (stamp_ns - t) * 1e-9 for t in self._last_image_ns
        )
        return self._driver.step(
            DriveInputs(
                seen,
                pointing.steering_angle,
                distance,
                self.sectors,
                laser_age,
                camera_age,
                self.heads.reading_age_s(stamp_ns),
            )
        )

    def _target_for_laser(self, reading: LaserReading) -> tuple[float, float] | None:
        """Where the target stands, so that the laser does not take it for an obstacle: the
        recent triangulated fix, or with one camera the nearest return along its ray."""
        fix = self.heads.recent_fix(reading.stamp_ns)
        if fix is not None:
            return fix.x, fix.y
        ray = self.heads.recent_ray(reading.stamp_ns)
        if ray is None:
            return None
        origin, azimuth = ray
        return self._splitter.nearest_on_ray(reading, origin, azimuth)
