"""Where messages come from: a source spec turned into an async stream of messages.

`sim` (the default) runs the embedded simulator; `video:PATH` reads a video file; `zenoh` listens
to a robot (or `tracklens sim-robot`) over zenoh; `mcap:PATH` replays a recording (an MCAP file
or a ROS 2 bag folder). Replay of a finite source is as fast as possible and deterministic unless
`realtime` paces it by the messages' own stamps.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator, Iterable
from dataclasses import dataclass
from typing import Protocol, TypeVar

from tracklens.app.sources.readings import laser_reading, odometry_reading, pan_tilt_reading
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import BallTruth, SimCamera
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.compat import StrEnum

SimMessage = CameraFrame | Odometry | BallTruth
YIELD_EVERY = 8  # let the event loop breathe (signals, other tasks) every few messages


class Stamped(Protocol):
    """A message with its sensor stamp: what replay() paces by."""

    @property
    def stamp_ns(self) -> int: ...


M = TypeVar("M", bound=Stamped)


class SourceKind(StrEnum):
    """Where a run's messages come from: the kinds `--source` names."""

    SIM = "sim"  # the embedded simulator, sim:SCENARIO
    VIDEO = "video"  # video:PATH, a video file
    ZENOH = "zenoh"  # a robot, or `tracklens sim-robot`, over zenoh
    MCAP = "mcap"  # mcap:PATH, an MCAP file or a ROS 2 bag folder
    DEVICES = "devices"  # local devices: camera:0+laser:/dev/ttyACM0+base:/dev/ttyUSB0


@dataclass(frozen=True)
class SourceSpec:
    kind: SourceKind
    target: str  # scenario name, file path, device spec, or "" for zenoh

    @classmethod
    def parse(cls, text: str, scenario: str) -> SourceSpec:
        kind, _, target = text.partition(":")
        if kind == SourceKind.SIM:
            return cls(SourceKind.SIM, target or scenario)
        if kind in (SourceKind.VIDEO, SourceKind.MCAP) and target:
            return cls(SourceKind(kind), target)
        if kind == SourceKind.ZENOH and not target:
            return cls(SourceKind.ZENOH, "")
        if kind in ("camera", "laser", "base") and target:
            return cls(SourceKind.DEVICES, text)  # checked part by part by drivers.devices
        raise ValueError(
            f"unknown source '{text}': use sim, sim:SCENARIO, video:PATH (a video file),"
            " zenoh (a robot or `tracklens sim-robot`), mcap:PATH (an MCAP file or a ROS 2"
            " bag folder), or local devices (camera:0+laser:/dev/ttyACM0+base:/dev/ttyUSB0)"
        )

    def __str__(self) -> str:
        if self.kind == SourceKind.DEVICES:
            return self.target
        return f"{self.kind}:{self.target}" if self.target else self.kind


def pinhole_from_sim(camera: SimCamera) -> PinholeCamera:
    return PinholeCamera(
        width=camera.width,
        height=camera.height,
        fx=camera.fx,
        fy=camera.fy,
        cx=camera.cx,
        cy=camera.cy,
        mount_height_m=camera.mount_height_m,
        pitch_deg=camera.pitch_deg,
    )


async def replay(messages: Iterable[M], *, realtime: bool = False) -> AsyncIterator[M]:
    """Hand a finite, timestamp-ordered stream to the loop; paced by stamps when realtime."""
    start_wall: float | None = None
    start_stamp = 0
    for i, message in enumerate(messages):
        if realtime:
            if start_wall is None:
                start_wall, start_stamp = time.monotonic(), message.stamp_ns
            due = start_wall + (message.stamp_ns - start_stamp) * 1e-9
            delay = due - time.monotonic()
            if delay > 0:
                await asyncio.sleep(delay)
                yield message
                continue
        if i % YIELD_EVERY == 0:  # also when realtime falls behind: signals must get through
            await asyncio.sleep(0)
        yield message


# --------------------------------------------------------------------------------------------
# The follower: the indoor simulator's specs and messages in the pipeline's terms


def follow_cameras_from_sim(specs) -> tuple:
    """The pipeline's CameraGeometry of each simulated pan/tilt camera (PanTiltCameraSpec)."""
    from tracklens.pipelines.follow.pipeline import CameraGeometry

    return tuple(
        CameraGeometry(
            camera_id=s.camera_id,
            width=s.width,
            height=s.height,
            fx=s.fx,
            fy=s.fy,
            cx=s.cx,
            cy=s.cy,
            y_m=s.y_m,
            pan_min=s.pan_limits[0],
            pan_max=s.pan_limits[1],
            tilt_min=s.tilt_limits[0],
            tilt_max=s.tilt_limits[1],
            x_m=s.x_m,
        )
        for s in specs
    )


def follow_layouts_from_sim(specs) -> tuple:
    """How the blueprint draws each camera (image size, mount, intrinsics)."""
    from tracklens.blueprints.follow import CameraLayout
    from tracklens.blueprints.scene import Intrinsics

    return tuple(
        CameraLayout(
            s.camera_id,
            s.width,
            s.height,
            s.x_m,
            s.y_m,
            s.z_m,
            Intrinsics(s.width, s.height, s.fx, s.fy, s.cx, s.cy),
        )
        for s in specs
    )


def follow_readers():
    """Converters from drivers messages to the follower's readings: (pan/tilt, laser, odometry)."""
    return pan_tilt_reading, laser_reading, odometry_reading
