"""A fake world and a fake follower for the follow run: 20 Hz frames, a target in view on
chosen frames."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tracklens.drivers.messages import (
    CameraFrame,
    LaserScan,
    Odometry,
    PanTiltCommand,
    PanTiltState,
    VelocityCommand,
)
from tracklens.pipelines.follow.config import PanTiltReading
from tracklens.pipelines.follow.drive import DriveInputs, DriveLimits, Driver
from tracklens.pipelines.follow.laser import LaserConfig, LaserReading
from tracklens.pipelines.follow.result import (
    CameraView,
    FollowState,
    FollowStepResult,
    LaserSectors,
)
from tracklens.pipelines.follow.steering import SteeringConfig

PERIOD_NS = 50_000_000  # 20 Hz frames
W, H = 32, 24  # image size


@dataclass(frozen=True)
class FakeCameraTruth:
    camera_id: str
    visible_fraction: float


@dataclass(frozen=True)
class FakeTruth:
    stamp_ns: int
    frame: int
    target_distance_m: float
    target_bearing_rad: float
    clearance_m: float
    collided: bool
    robot_x: float
    robot_y: float
    robot_theta: float
    cameras: tuple[FakeCameraTruth, ...]


class FakeWorld:
    """Frames at 20 Hz; the target is in view during `visible` frames (a bright image); the
    laser every other frame unless `laser_until` stops it; `failed` cameras send no frames
    from `fail_at`; frames stop after `frames_until` (laser and odometry go on)."""

    def __init__(
        self,
        n: int = 40,
        visible: range = range(5, 30),
        laser_until: int | None = None,
        failed: str | None = None,
        fail_at: int = 0,
        frames_until: int | None = None,
    ) -> None:
        self.n, self.visible, self.laser_until = n, visible, laser_until
        self.failed, self.fail_at, self.frames_until = failed, fail_at, frames_until
        self.velocity: list[VelocityCommand] = []
        self.pan_tilt: list[PanTiltCommand] = []
        self.x = 0.0
        self._v = 0.0

    def command_velocity(self, command: VelocityCommand) -> None:
        self.velocity.append(command)
        self._v = command.linear_x

    def command_pan_tilt(self, command: PanTiltCommand) -> None:
        self.pan_tilt.append(command)

    def stream(self):
        for k in range(self.n):
            t = k * PERIOD_NS
            self.x += self._v * PERIOD_NS * 1e-9  # the last command acts over this period
            seen = k in self.visible
            frames = self.frames_until is None or k < self.frames_until
            for cid in ("left", "right"):
                ok = not (cid == self.failed and k >= self.fail_at)
                yield PanTiltState(t, cid, 0.0, 0.0, ok)
            for cid in ("left", "right"):
                if frames and not (cid == self.failed and k >= self.fail_at):
                    yield CameraFrame(t, cid, np.full((H, W, 3), 200 if seen else 20, np.uint8))
            if frames:
                yield FakeTruth(
                    t, k, 2.0, 0.1, 1.0, False, self.x, 0.0, 0.0,
                    (FakeCameraTruth("left", 1.0 if seen else 0.0),
                     FakeCameraTruth("right", 1.0 if seen else 0.0)),
                )  # fmt: skip
            if k % 2 == 0 and (self.laser_until is None or k < self.laser_until):
                yield LaserScan(t + 1, -math.pi / 2, math.pi / 180, np.full(181, 3.0), 30.0)
            yield Odometry(t + 2, self.x, 0.0, 0.0, self._v, 0.0, 0.0)


class FakeFollower:
    """Sees the target in a bright image and drives at 0.5 m/s while it does; when it may move
    and why it stops are the real follower's decisions (pipelines.follow.drive), on the
    fake's sightings and its inputs' ages."""

    def __init__(self) -> None:
        self.frame = 0
        self.pan_readings: list[PanTiltReading] = []
        self.laser_readings = 0
        self.calls: list[dict[str, bool]] = []
        self._laser_ns: int | None = None
        self._image_ns: int | None = None
        self._pan_ns: dict[str, int | None] = {}  # each head's last working reading
        limits = DriveLimits(True, 0.2, 0.2, 0.2, 0.5)
        self.driver = Driver(limits, SteeringConfig(), LaserConfig())

    def on_pan_tilt(self, reading: PanTiltReading) -> None:
        self.pan_readings.append(reading)
        self._pan_ns[reading.camera_id] = reading.stamp_ns if reading.ok else None

    def on_laser(self, reading: LaserReading) -> None:
        self.laser_readings += 1
        self._laser_ns = reading.stamp_ns

    def on_frames(self, stamp_ns: int, images: dict[str, np.ndarray | None]) -> FollowStepResult:
        self.calls.append({k: v is not None for k, v in images.items()})
        views = []
        for cid in ("left", "right"):
            img = images.get(cid)
            det = img is not None and float(img.mean()) > 100
            region = np.ones((H, W), bool) if det else None
            views.append(
                CameraView(cid, det, region, (16.0, 12.0) if det else None, W * H if det else 0,
                           0, 0.0, 0.0, 0.0, 0.0)
            )  # fmt: skip
        if any(img is not None for img in images.values()):
            self._image_ns = stamp_ns
        seen = any(v.detected for v in views)
        laser_age = None if self._laser_ns is None else (stamp_ns - self._laser_ns) * 1e-9
        camera_age = math.inf if self._image_ns is None else (stamp_ns - self._image_ns) * 1e-9
        sectors = LaserSectors(3.0, 3.0, 3.0, 1.0, 1.0)
        pans = [t for t in self._pan_ns.values() if t is not None]
        pan_age = None if not pans else (stamp_ns - min(pans)) * 1e-9
        inputs = DriveInputs(seen, 0.0, 2.0, sectors, laser_age, camera_age, pan_age)
        drive = self.driver.step(inputs)
        if drive.stop is None:
            lin, ang = 0.5, 0.1
        elif drive.state is FollowState.WAITING:
            lin, ang = 0.05, 0.0  # a careless pipeline that creeps while waiting: not published
        else:
            lin, ang = 0.0, 0.0
        result = FollowStepResult(
            frame=self.frame, stamp_ns=stamp_ns, state=drive.state, seed=None,
            cameras=tuple(views), motion_mask=None, steering_angle=0.0 if seen else None,
            distance_m=2.0 if seen else None, sectors=sectors, rule=None, linear=lin,
            angular=ang, events=drive.events, stop=drive.stop, decisions=drive.decisions,
        )  # fmt: skip
        self.frame += 1
        return result
