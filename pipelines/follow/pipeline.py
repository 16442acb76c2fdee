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
from dataclasses import dataclass, field

import numpy as np
from tracklens.pipelines.follow.drive import Drive, DriveInputs, DriveLimits, Driver
from tracklens.pipelines.follow.hsi import HsiImage, to_hsi
from tracklens.pipelines.follow.laser import (
    LaserConfig,
    LaserReading,
    SectorSplitter,
)
from tracklens.pipelines.follow.motion import (
    MotionConfig,
    MotionDetector,
    MotionResult,
    hue_shift_deg,
    learn_colour,
)
from tracklens.pipelines.follow.pantilt import (
    Limits,
    PanTiltConfig,
    failover_pan,
    forced_pan_at_range,
    grid_region,
    pan_command,
    shared_tilt_command,
)
from tracklens.pipelines.follow.region_growing import (
    ColourModel,
    GrowConfig,
    Region,
    find_seed_pixel,
    grow_region,
)
from tracklens.pipelines.follow.result import (
    CameraView,
    FollowState,
    FollowStepResult,
    LaserSectors,
)
from tracklens.pipelines.follow.steering import SteeringConfig
from tracklens.pipelines.follow.triangulation import TargetFix, centroid_azimuth, triangulate
from tracklens.pipelines.odometry import OdometryReading
from tracklens.pipelines.ranges import ranged


@dataclass(frozen=True)
class CameraGeometry:
    camera_id: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    y_m: float  # mount, robot frame (the paper: +-0.175, left positive)
    pan_min: float = math.radians(-100.0)  # rad (the paper's SONY EVI-D30: +-100, -25..+25)
    pan_max: float = math.radians(100.0)
    tilt_min: float = math.radians(-25.0)
    tilt_max: float = math.radians(25.0)
    x_m: float = 0.0

    @property
    def limits(self) -> Limits:
        return Limits(self.pan_min, self.pan_max, self.tilt_min, self.tilt_max)


@dataclass(frozen=True)
class PanTiltReading:
    stamp_ns: int
    camera_id: str
    pan: float  # rad, left positive
    tilt: float  # rad, up positive
    ok: bool = True  # False: the camera has failed (its frames are ignored)


@dataclass(frozen=True)
class FollowConfig:
    # A known colour: its hue range (degrees, counter-clockwise, (350, 10) wraps) and intensity
    # range; both None: learn it from the first moving object.
    known_hue_deg: tuple[float, float] | None = ranged(None, ge=0, le=360)
    known_intensity: tuple[float, float] | None = ranged(None, ge=0, le=255)
    grow: GrowConfig = field(default_factory=GrowConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    pantilt: PanTiltConfig = field(default_factory=PanTiltConfig)
    laser: LaserConfig = field(default_factory=LaserConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)
    # the paper: "the velocity of the robot reduces to half"
    avoid_speed_factor: float = ranged(0.5, ge=0, le=1)
    require_laser: bool = True  # no laser scan (or a stale one): the robot does not move
    # the stale limits (DESIGN.md: no command from data older than 200 ms)
    laser_timeout_s: float = ranged(0.2, gt=0)
    camera_timeout_s: float = ranged(0.2, gt=0)
    still_linear: float = 0.02  # m/s: odometry below this (and ...) the robot is still
    still_angular: float = 0.02  # rad/s
    relearn_frames: int = 15  # learned colour: try the last region's box this many frames
    relearn_max_hue_shift_deg: float = 30.0  # ... accepting a new colour this close to the old
    max_range_m: float = ranged(15.0, gt=0)  # triangulations beyond are rejected

    def __post_init__(self) -> None:
        if (self.known_hue_deg is None) != (self.known_intensity is None):
            raise ValueError("known_hue_deg and known_intensity: give both or neither")


@dataclass
class _Camera:
    geometry: CameraGeometry
    motion: MotionDetector
    reading: PanTiltReading | None = None
    pan_command: float | None = None
    tilt_command: float | None = None
    centroid: tuple[float, float] | None = None  # last frame's, when it saw the target
    bbox: tuple[int, int, int, int] | None = None  # last region's box, kept through a loss
    last_image_ns: int | None = None
    forced: bool = False  # last frame's command came from the failover


class FollowPipeline:
    def __init__(
        self, config: FollowConfig, cameras: tuple[CameraGeometry, CameraGeometry]
    ) -> None:
        if len(cameras) != 2:
            raise ValueError("the follower needs exactly two cameras (left, right)")
        self.config = config
        self.geometry = cameras
        self._cams = [_Camera(g, MotionDetector(config.motion)) for g in cameras]
        self.model: ColourModel | None = None
        if config.known_hue_deg is not None and config.known_intensity is not None:
            self.model = ColourModel.from_ranges(config.known_hue_deg, config.known_intensity)
        self.state = FollowState.WAITING
        self._splitter = SectorSplitter(config.laser)
        limits = DriveLimits(
            config.require_laser,
            config.laser_timeout_s,
            config.camera_timeout_s,
            config.avoid_speed_factor,
        )
        self._driver = Driver(limits, config.steering, config.laser)
        self._laser_stamp: int | None = None
        self.sectors: LaserSectors | None = None
        self._odometry: OdometryReading | None = None
        self._last_command = (0.0, 0.0)
        self._fix: TargetFix | None = None
        self._fix_ns: int | None = None
        self._ray: tuple[tuple[float, float], float] | None = None  # one camera's (origin, az)
        self._ray_ns: int | None = None
        self._laser_target: tuple[float, float] | None = None  # the target as the laser sees it
        self._frames_since_seen: int | None = None  # None: never seen
        self._frame = -1

    # --- inputs -----------------------------------------------------------------------------

    def on_pan_tilt(self, reading: PanTiltReading) -> None:
        for cam in self._cams:
            if cam.geometry.camera_id == reading.camera_id:
                cam.reading = reading
                return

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
        cfg = self.config
        events: list[str] = []
        hsis: list[HsiImage | None] = []
        for cam in self._cams:
            g = cam.geometry
            image = images.get(g.camera_id)
            if image is not None and cam.reading is not None and not cam.reading.ok:
                image = None  # a failed camera's frames are not trusted
            if image is not None and image.shape[:2] != (g.height, g.width):
                raise ValueError(
                    f"camera {g.camera_id}: frame {image.shape[1]}x{image.shape[0]}, "
                    f"expected {g.width}x{g.height}"
                )
            if image is not None:
                cam.last_image_ns = stamp_ns
            hsis.append(None if image is None else to_hsi(image))

        seed_override, motion_mask = self._motion(stamp_ns, hsis, events)
        regions = self._regions(hsis, seed_override)
        if self.model is not None and cfg.known_hue_deg is None and not any(regions):
            regions = self._relearn(hsis, regions, events)
        for cam, region in zip(self._cams, regions, strict=True):
            if region is not None:
                cam.centroid, cam.bbox = region.centroid, region.bbox
            else:
                cam.centroid = None

        views, phi, fix = self._point_cameras(stamp_ns, regions, events)
        seen = any(r is not None for r in regions)
        drive = self._drive(stamp_ns, seen, phi, fix)
        events.extend(drive.events)
        if seen:
            self._frames_since_seen = 0
        elif self._frames_since_seen is not None:
            self._frames_since_seen += 1
        self.state = drive.state
        self._last_command = (drive.linear, drive.angular)
        return FollowStepResult(
            frame=self._frame,
            stamp_ns=stamp_ns,
            state=drive.state,
            seed=None if self.model is None else self.model.seed,
            cameras=tuple(views),
            motion_mask=motion_mask,
            steering_angle=phi,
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

    # --- colour -----------------------------------------------------------------------------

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
        tol = math.radians(cfg.pantilt.settle_tol_deg)
        for cam in self._cams:
            r = cam.reading
            if r is None or cam.pan_command is None:
                continue
            if abs(r.pan - cam.pan_command) > tol or abs(r.tilt - (cam.tilt_command or 0.0)) > tol:
                return False
        return True

    def _motion(
        self, stamp_ns: int, hsis: list[HsiImage | None], events: list[str]
    ) -> tuple[list[tuple[int, int] | None], np.ndarray | None]:
        """Unknown colour: learn it from the first moving object (and again while LOST)."""
        override: list[tuple[int, int] | None] = [None, None]
        looking = self.config.known_hue_deg is None and (
            self.model is None or self.state is FollowState.LOST
        )
        if not looking:
            return override, None
        if not self._still():
            for cam in self._cams:
                cam.motion.reset()
            return override, None
        mask = None
        learned_here = False
        for i, (cam, hsi) in enumerate(zip(self._cams, hsis, strict=True)):
            if hsi is None:
                continue
            res: MotionResult | None = cam.motion.step(stamp_ns, hsi.intensity)
            if res is None:
                continue
            if mask is None or res.moving:
                mask = res.mask if mask is None or not learned_here else mask
            if learned_here or not res.moving or res.roi is None:
                continue
            grow = self.config.grow
            learned = learn_colour(hsi, res.roi, self.config.motion, grow)
            if learned is None:
                continue
            old = self.model
            self.model = ColourModel.around(
                learned.seed, grow.hue_tolerance_deg, grow.intensity_tolerance
            )
            override[i] = learned.seed_px
            mask = res.mask
            learned_here = True
            events.append(
                f"colour {'learned' if old is None else 'relearned'}: "
                f"H {learned.seed.hue_deg:.0f} I {learned.seed.intensity:.0f} "
                f"(motion {100 * res.fraction:.1f} % in camera {cam.geometry.camera_id})"
            )
            for other in self._cams:
                other.motion.reset()
        return override, mask

    def _regions(
        self, hsis: list[HsiImage | None], override: list[tuple[int, int] | None]
    ) -> list[Region | None]:
        out: list[Region | None] = []
        model = self.model
        grow = self.config.grow
        for cam, hsi, seed_px in zip(self._cams, hsis, override, strict=True):
            if hsi is None or model is None:
                out.append(None)
                continue
            if seed_px is None:
                seed_px = find_seed_pixel(hsi, model, grow.min_saturation, near=cam.centroid)
            out.append(None if seed_px is None else grow_region(hsi, seed_px, model, grow))
        return out

    def _relearn(
        self, hsis: list[HsiImage | None], regions: list[Region | None], events: list[str]
    ) -> list[Region | None]:
        """Section 2.2.2: the seed cannot be found: recompute the colour over the region of
        interest (the last region's box), within `relearn_max_hue_shift_deg` of the old one."""
        cfg = self.config
        since = self._frames_since_seen
        if self.model is None or since is None or since >= cfg.relearn_frames:
            return regions
        grow = cfg.grow
        for i, (cam, hsi) in enumerate(zip(self._cams, hsis, strict=True)):
            if hsi is None or cam.bbox is None:
                continue
            learned = learn_colour(hsi, cam.bbox, cfg.motion, grow)
            if learned is None:
                continue
            if hue_shift_deg(learned.seed, self.model.seed) > cfg.relearn_max_hue_shift_deg:
                continue
            model = ColourModel.around(
                learned.seed, grow.hue_tolerance_deg, grow.intensity_tolerance
            )
            region = grow_region(hsi, learned.seed_px, model, grow)
            if region is None:
                continue
            self.model = model
            events.append(
                f"colour relearned: H {learned.seed.hue_deg:.0f} I {learned.seed.intensity:.0f}"
                f" (seed lost; region of interest of camera {cam.geometry.camera_id})"
            )
            regions = list(regions)
            regions[i] = region
            return regions
        return regions

    # --- cameras ----------------------------------------------------------------------------

    def _point_cameras(
        self, stamp_ns: int, regions: list[Region | None], events: list[str]
    ) -> tuple[list[CameraView], float | None, TargetFix | None]:
        cfg = self.config.pantilt
        measured = [
            (0.0, 0.0) if c.reading is None else (c.reading.pan, c.reading.tilt) for c in self._cams
        ]
        grid = [0, 0]
        pan_cmd: list[float] = []
        for i, (cam, region) in enumerate(zip(self._cams, regions, strict=True)):
            g = cam.geometry
            if region is not None:
                grid[i] = grid_region(*region.centroid, g.width, g.height, cfg.outer_fraction)
                pan_cmd.append(pan_command(measured[i][0], cam.pan_command, grid[i], g.limits, cfg))
            else:
                held = measured[i][0] if cam.pan_command is None else cam.pan_command
                pan_cmd.append(held)

        azimuths: list[float | None] = []
        for i, (cam, region) in enumerate(zip(self._cams, regions, strict=True)):
            g = cam.geometry
            if region is None:
                azimuths.append(None)
            else:
                u, v = region.centroid
                azimuths.append(centroid_azimuth(*measured[i], u, v, g.fx, g.fy, g.cx, g.cy))

        fix = None
        if azimuths[0] is not None and azimuths[1] is not None:
            g0, g1 = self.geometry
            fix = triangulate(
                (g0.x_m, g0.y_m),
                azimuths[0],
                (g1.x_m, g1.y_m),
                azimuths[1],
                self.config.max_range_m,
            )
            if fix is not None:
                self._fix, self._fix_ns = fix, stamp_ns

        forced = [False, False]
        seeing = [i for i in range(2) if regions[i] is not None]
        # one camera sees the target (a region, so an azimuth): the other is steered by it
        if len(seeing) == 1 and (az_b := azimuths[seeing[0]]) is not None:
            b = seeing[0]
            a = 1 - b
            ga, gb = self.geometry[a], self.geometry[b]
            self._ray, self._ray_ns = ((gb.x_m, gb.y_m), az_b), stamp_ns
            recent = self._fix_ns is not None and (stamp_ns - self._fix_ns) * 1e-9 <= (
                cfg.range_memory_s
            )
            if recent and self._fix is not None:
                pan_cmd[a] = forced_pan_at_range(
                    az_b,
                    (gb.x_m, gb.y_m),
                    (ga.x_m, ga.y_m),
                    self._fix.distance_m,
                    ga.limits,
                )
                how = f"along {gb.camera_id}'s ray at {self._fix.distance_m:.2f} m"
            else:
                # The paper's "angle of the second camera": we take the azimuth of its centroid
                # (its pan once the target is centred; right also while it is not yet).
                pan_cmd[a], mode = failover_pan(az_b, ga.limits, cfg)
                how = ("the mirror of " if mode == "mirror" else "the pan of ") + gb.camera_id
            forced[a] = True
            if not self._cams[a].forced:
                events.append(
                    f"camera {ga.camera_id} lost the target / forced to {how}: "
                    f"{math.degrees(pan_cmd[a]):.1f} deg"
                )
        for i, cam in enumerate(self._cams):
            cam.forced = forced[i]

        rows = [r.centroid[1] for r in regions if r is not None]
        g0 = self.geometry[0]
        last_tilt = self._cams[0].tilt_command
        tilt = shared_tilt_command(
            [m[1] for m in measured],
            last_tilt,
            rows,
            g0.height,
            [g.limits for g in self.geometry],
            cfg,
        )

        views = []
        for i, (cam, region) in enumerate(zip(self._cams, regions, strict=True)):
            cam.pan_command, cam.tilt_command = pan_cmd[i], tilt
            views.append(
                CameraView(
                    camera_id=cam.geometry.camera_id,
                    detected=region is not None,
                    region=None if region is None else region.mask,
                    centroid=None if region is None else region.centroid,
                    pixels=0 if region is None else region.pixels,
                    grid_region=grid[i],
                    pan=measured[i][0],
                    tilt=measured[i][1],
                    pan_command=pan_cmd[i],
                    tilt_command=tilt,
                    forced=forced[i],
                )
            )

        phi = None
        if seeing:
            if fix is not None:
                phi = fix.bearing
            else:
                # a camera without the target counts by its pan
                looks = [
                    pan if az is None else az for az, pan in zip(azimuths, pan_cmd, strict=True)
                ]
                phi = sum(looks) / 2.0
        return views, phi, fix

    # --- the base ---------------------------------------------------------------------------

    def _drive(self, stamp_ns: int, seen: bool, phi: float | None, fix: TargetFix | None) -> Drive:
        """The base's command and the step's decisions (pipelines.follow.drive)."""
        distance = fix.distance_m if fix is not None else self._recent_distance(stamp_ns)
        if distance is None and self._laser_target is not None:
            # One camera: no triangulation, but the laser's range along its ray.
            distance = math.hypot(*self._laser_target)
        laser_age = None if self._laser_stamp is None else (stamp_ns - self._laser_stamp) * 1e-9
        camera_age = min(
            math.inf if c.last_image_ns is None else (stamp_ns - c.last_image_ns) * 1e-9
            for c in self._cams
        )
        return self._driver.step(
            DriveInputs(seen, phi, distance, self.sectors, laser_age, camera_age)
        )

    def _target_for_laser(self, reading: LaserReading) -> tuple[float, float] | None:
        """Where the target stands, so that the laser does not take it for an obstacle: the
        recent triangulated fix, or with one camera the nearest return along its ray."""
        if self._recent_distance(reading.stamp_ns) is not None and self._fix is not None:
            return self._fix.x, self._fix.y
        if self._ray is None or self._ray_ns is None:
            return None
        if (reading.stamp_ns - self._ray_ns) * 1e-9 > self.config.pantilt.range_memory_s:
            return None
        origin, azimuth = self._ray
        return self._splitter.nearest_on_ray(reading, origin, azimuth)

    def _recent_distance(self, stamp_ns: int) -> float | None:
        if self._fix is None or self._fix_ns is None:
            return None
        if (stamp_ns - self._fix_ns) * 1e-9 > self.config.pantilt.range_memory_s:
            return None
        return self._fix.distance_m
