"""One `tracklens run --pipeline follow`: the indoor simulator or a robot, the follower of
paper 2, and its outputs, wired from the CLI's arguments (the ball's: app.runs.ball_session)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tracklens.app.config import ConfigError, load_follow_config
from tracklens.app.errors import UserError
from tracklens.app.health import Health
from tracklens.app.outputs.follow_csv import FollowTracksWriter
from tracklens.app.outputs.rerun_sink import RerunSink
from tracklens.app.runs.ball import run
from tracklens.app.runs.ball_session import (
    disk_reporter,
    finish_outputs,
    image_limits,
    is_live,
    open_run_recording,
    report_outputs,
    ros_streams,
)
from tracklens.app.runs.follow import FollowRun, FollowSummary
from tracklens.app.sources.checks import InputChecks, checked
from tracklens.app.sources.spec import SourceKind, SourceSpec, replay
from tracklens.app.sources.time_sanity import for_source
from tracklens.blueprints.follow import DEFAULT_SECTORS, SectorLayout
from tracklens.blueprints.items import ItemLog
from tracklens.blueprints.video import FrameLogger

KNOWN_HUE_HALF_WIDTH_DEG = 15.0  # the paper's example: a T-shirt's hue 310-340, intensity 125-145
KNOWN_INTENSITY_HALF_WIDTH = 15.0


@dataclass
class FollowSession:
    spec: SourceSpec
    messages: AsyncIterator
    follow_run: FollowRun
    sink: RerunSink | None
    tracks: FollowTracksWriter | None
    save: Path | None
    live: Any = None
    checks: InputChecks = field(default_factory=lambda: InputChecks(Health()))
    sectors: SectorLayout = DEFAULT_SECTORS  # the laser as the views draw it

    async def execute(self) -> FollowSummary:
        try:
            return await run(self.follow_run, self.messages)
        finally:
            finish_outputs(self, self.follow_run.summary.frames)

    def report(self, summary: FollowSummary) -> None:
        states = ", ".join(f"{n} {s}" for s, n in summary.states.most_common())
        clearance = (
            f"; min clearance {summary.min_clearance_m:.2f} m, {summary.collisions} collisions"
            if math.isfinite(summary.min_clearance_m)
            else ""
        )
        print(
            f"tracklens: {summary.frames} frames from {self.spec} in {summary.wall_s:.1f} s "
            f"(pipeline {summary.ms_per_frame():.2f} ms/frame); target seen in "
            f"{summary.detections}; {states or 'no frames'}; {summary.stops} stops"
            f" ({summary.stale_stops} for stale inputs){clearance}"
        )
        report_outputs(summary, self.live, self.sink, self.tracks, self.save, self.checks.health)


def known_colour_ranges(hue_deg: float, intensity: float) -> tuple[tuple, tuple]:
    """A predetermined colour's hue and intensity ranges about its rendered H and I."""
    h, i = KNOWN_HUE_HALF_WIDTH_DEG, KNOWN_INTENSITY_HALF_WIDTH
    hue = ((hue_deg - h) % 360.0, (hue_deg + h) % 360.0)
    return hue, (max(intensity - i, 0.0), min(intensity + i, 255.0))


def follow_defaults(info: Any) -> dict[str, Any]:
    """The FollowConfig values a run takes from the app and the scenario (its ScenarioInfo):
    the stale limits, and the target's colour where the scenario makes it known."""
    from tracklens.app.health import STALE_NS

    timeout_s = STALE_NS / 1e9
    defaults: dict[str, Any] = {"laser_timeout_s": timeout_s, "camera_timeout_s": timeout_s}
    if info.known_colour:
        hue, intensity = known_colour_ranges(info.target.hue_deg, info.target.intensity)
        defaults |= {"known_hue_deg": hue, "known_intensity": intensity}
    return defaults


def prepare_follow_run(args: argparse.Namespace) -> FollowSession:
    from tracklens.app.outputs.follow_csv import FollowTracksWriter
    from tracklens.app.runs.follow import FollowRun
    from tracklens.app.sources.spec import (
        follow_cameras_from_sim,
        follow_layouts_from_sim,
        follow_readers,
    )
    from tracklens.blueprints import follow as follow_blueprint
    from tracklens.pipelines.follow.pipeline import FollowPipeline

    try:
        from tracklens.drivers.sim.indoor import (
            DEFAULT_FOLLOW_SCENARIO,
            FOLLOW_SCENARIOS,
            FollowSimulator,
            FollowTruth,
        )
    except ImportError as e:
        raise UserError(f"the indoor simulator is not available: {e}") from None
    try:
        spec = SourceSpec.parse(args.source, args.scenario or DEFAULT_FOLLOW_SCENARIO)
    except ValueError as e:
        raise UserError(str(e)) from None
    if spec.kind in (SourceKind.VIDEO, SourceKind.DEVICES):
        raise UserError("--pipeline follow needs two pan/tilt cameras: sim, zenoh or mcap:PATH")
    scenario = (
        spec.target if spec.kind == SourceKind.SIM else args.scenario or DEFAULT_FOLLOW_SCENARIO
    )
    if scenario not in FOLLOW_SCENARIOS:
        known = ", ".join(FOLLOW_SCENARIOS)
        raise UserError(f"unknown follow scenario '{scenario}' (known: {known})")
    if args.camera_config is not None:
        raise UserError("--camera-config is for the ball pipeline")
    # a robot's pan/tilt cameras and laser are the simulator's (the geometry of paper 2's robot);
    # the scenario names the target's colour when it is known
    sim = FollowSimulator(scenario, seed=args.seed)
    info = sim.info
    defaults = follow_defaults(info)
    health = Health()
    try:
        config = load_follow_config(args.config, defaults)
        messages = live = None
        commands: Any = sim
        if spec.kind != SourceKind.SIM:
            limits = image_limits({c.camera_id: (c.width, c.height) for c in sim.cameras})
            messages, live, commands = ros_streams(args, spec, health, limits, "follow")
    except ConfigError as e:
        raise UserError(str(e)) from None
    pipeline = FollowPipeline(config, follow_cameras_from_sim(sim.cameras))
    layouts = follow_layouts_from_sim(sim.cameras)

    laser = config.laser
    sectors = SectorLayout(
        laser.front_deg, laser.left_deg, laser.right_deg, laser.safety_m, height_m=sim.laser.z_m
    )
    sink = None
    save = None if args.no_rerun else args.save
    recording = open_run_recording(
        args,
        spec,
        follow_blueprint.blueprint(),
        {
            "known_colour": str(info.known_colour),
            "target_hue_deg": f"{info.target.hue_deg:.0f}",
            "target_intensity": f"{info.target.intensity:.0f}",
        },
    )
    if recording is not None:
        frames = FrameLogger(args.video)
        follow_blueprint.log_static(recording, sectors, frames, layouts)
        sink = RerunSink(recording, ItemLog(frames), lossless=not is_live(args, spec))
    tracks = None
    if args.tracks_out:
        tracks = FollowTracksWriter(args.tracks_out, disk_reporter(health, args.tracks_out))
    to_pan_tilt, to_laser, to_odometry = follow_readers()
    follow_run = FollowRun(
        pipeline,
        commands if commands is not None else _NoCommands(),
        to_pan_tilt=to_pan_tilt,
        to_laser=to_laser,
        to_odometry=to_odometry,
        truth_type=FollowTruth,
        sink=sink,
        tracks=tracks,
        max_frames=args.frames,
        layouts=layouts,
        sectors=sectors,
        laser_x_m=sim.laser.x_m,
        health=health,
    )
    if messages is None:
        messages = replay(sim.stream(), realtime=args.realtime)
    checks = InputChecks(
        health,
        frame_sizes={c.camera_id: (c.width, c.height) for c in layouts},
        time=for_source(spec.kind, getattr(args, "clock_tolerance_ms", None)),
    )
    if save is not None and save.suffix != ".rrd":
        print(f"tracklens: warning: {save} does not end in .rrd", file=sys.stderr)
    session = FollowSession(
        spec, checked(messages, checks), follow_run, sink, tracks, save, live, checks, sectors
    )
    return session


class _NoCommands:
    """A recording is not a robot: its replay computes the commands and sends them nowhere."""

    def command_velocity(self, command: Any) -> None:
        pass

    def command_pan_tilt(self, command: Any) -> None:
        pass
