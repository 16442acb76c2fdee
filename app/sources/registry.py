"""The source kinds `--source` names, each opened by its own module: the one table to extend.

A new kind is a member of `SourceKind` with its usage line (app.sources.spec), a module with
its `parse_*` and `open_*` functions, and a line in `SOURCES` below saying what it is: live or
not, which pipelines it can feed, whether its topics describe the camera.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from tracklens.app.errors import UserError
from tracklens.app.health import Health
from tracklens.app.options import RunOptions
from tracklens.app.sources import devices, mcap, sim, video, zenoh
from tracklens.app.sources.checks import InputChecks
from tracklens.app.sources.request import OpenedSource, SourceRequest
from tracklens.app.sources.spec import SOURCE_USAGE, SourceKind, SourceSpec
from tracklens.app.sources.time_sanity import for_source
from tracklens.pipelines.follow.pantilt import Limits


@dataclass(frozen=True)
class SourceEntry:
    parse: Callable[[str, str], SourceSpec | None]  # (text, default scenario): None, not mine
    open: Callable[[SourceRequest], OpenedSource]
    live: bool  # newest frame wins, and its stamps are checked against the local clock
    pipelines: tuple[str, ...]  # the pipelines it can feed
    describes_camera: bool = False  # its topics may carry the camera's calibration
    # a robot's streams: its camera is the simulator's robot's until --camera-config or its
    # topics say otherwise (a video's is a hand-held camera's)
    assumes_robot_camera: bool = False


SOURCES: dict[SourceKind, SourceEntry] = {
    SourceKind.SIM: SourceEntry(
        sim.parse_sim, sim.open_sim, live=False, pipelines=("ball", "follow")
    ),
    SourceKind.VIDEO: SourceEntry(
        video.parse_video, video.open_video, live=False, pipelines=("ball",)
    ),
    SourceKind.ZENOH: SourceEntry(
        zenoh.parse_zenoh,
        zenoh.open_zenoh,
        live=True,
        pipelines=("ball", "follow"),
        describes_camera=True,
        assumes_robot_camera=True,
    ),
    SourceKind.MCAP: SourceEntry(
        mcap.parse_mcap,
        mcap.open_mcap,
        live=False,
        pipelines=("ball", "follow"),
        describes_camera=True,
        assumes_robot_camera=True,
    ),
    SourceKind.DEVICES: SourceEntry(
        devices.parse_devices,
        devices.open_devices,
        live=True,
        pipelines=("ball",),
        assumes_robot_camera=True,
    ),
}


def parse_source(text: str, scenario: str) -> SourceSpec:
    """The `--source` text as a spec (`scenario`: a bare `sim`'s); ValueError naming what
    --source takes."""
    for entry in SOURCES.values():
        spec = entry.parse(text, scenario)
        if spec is not None:
            return spec
    raise ValueError(f"unknown source '{text}': use {', '.join(SOURCE_USAGE.values())}")


def entry_for(spec: SourceSpec, pipeline: str) -> SourceEntry:
    """The spec's entry, or a UserError when this pipeline cannot run on it."""
    entry = SOURCES[spec.kind]
    if pipeline not in entry.pipelines:
        kinds = ", ".join(str(k) for k, e in SOURCES.items() if pipeline in e.pipelines)
        raise UserError(f"--pipeline {pipeline} cannot run on {spec}: it takes {kinds}")
    return entry


def open_source(request: SourceRequest) -> OpenedSource:
    return entry_for(request.spec, request.pipeline).open(request)


def is_live(options: RunOptions, spec: SourceSpec) -> bool:
    """A robot, local devices, or a replay paced by --realtime: newest frame wins. Anything else
    (a file, a recording, the simulator unpaced) has no deadline, and its outputs lose nothing."""
    return SOURCES[spec.kind].live or options.realtime


def input_checks(
    spec: SourceSpec,
    options: RunOptions,
    health: Health,
    frame_sizes: dict[str, tuple[int, int]] | None = None,
    head_limits: dict[str, Limits] | None = None,
) -> InputChecks:
    """The checks every message of this source passes before the run sees it (frames of the
    run's cameras' sizes, pan/tilt readings within its heads' limits); a live source's stamps
    are judged against the local clock too (--clock-tolerance-ms)."""
    time = for_source(SOURCES[spec.kind].live, options.clock_tolerance_ms)
    return InputChecks(health, frame_sizes=frame_sizes, head_limits=head_limits, time=time)
