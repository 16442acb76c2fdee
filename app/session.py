"""One `tracklens run`: the source, the pipeline and the outputs, wired from the CLI's arguments."""

from __future__ import annotations

import argparse
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path

from app import __version__
from app.config import ConfigError, WorldConfig, load_pipeline_config, load_world
from app.errors import UserError
from app.rerun_sink import RerunSink, open_recording
from app.runner import BallRun, RunSummary, SourceError, run
from app.sources import SourceSpec, pinhole_from_sim, replay
from app.tracks_csv import TracksWriter
from blueprints import ball as ball_blueprint
from drivers.sim import DEFAULT_SCENARIO, BallSimulator
from drivers.video import VideoFileSource, VideoOpenError
from pipelines.ball.background import BACKGROUND_COLOURS
from pipelines.ball.pipeline import BallPipeline

APPLICATION_ID = "tracklens"


@dataclass
class BallSession:
    spec: SourceSpec
    messages: AsyncIterator
    ball_run: BallRun
    sink: RerunSink | None
    tracks: TracksWriter | None
    save: Path | None

    async def execute(self) -> RunSummary:
        try:
            return await run(self.ball_run, self.messages)
        except SourceError as e:
            raise UserError(str(e)) from None
        finally:
            if self.tracks is not None:
                self.tracks.close()
            if self.sink is not None:
                self.sink.close()

    def report(self, summary: RunSummary) -> None:
        states = ", ".join(f"{n} {s}" for s, n in summary.states.most_common())
        print(
            f"tracklens: {summary.frames} frames from {self.spec} in {summary.wall_s:.1f} s "
            f"(pipeline {summary.ms_per_frame():.2f} ms/frame); {summary.detections} detections; "
            f"{states or 'no frames'}; colour {summary.hue or 'not found'}"
        )
        if summary.skipped_frames:
            print(f"tracklens: {summary.skipped_frames} frames skipped (wrong size)")
        if self.sink is not None and self.sink.dropped:
            print(f"tracklens: {self.sink.dropped} log items dropped (the viewer fell behind)")
        if summary.interrupted:
            print(f"tracklens: stopped by {summary.interrupted}; outputs closed cleanly")
        if self.tracks is not None:
            print(f"tracklens: wrote {self.tracks.path}")
        if self.save is not None:
            print(f"tracklens: wrote {self.save}; open it with: rerun {self.save}")


def _world_for(
    args: argparse.Namespace, spec: SourceSpec, sim: BallSimulator | None
) -> WorldConfig:
    if args.camera_config is not None:
        return load_world(args.camera_config)
    if sim is not None:
        return WorldConfig(pinhole_from_sim(sim.camera), sim.ball_radius_m)
    return load_world(Path(__file__).with_name("default_camera.toml"))


def prepare_ball_run(args: argparse.Namespace) -> BallSession:
    try:
        spec = SourceSpec.parse(args.source, args.scenario or DEFAULT_SCENARIO)
        sim = None
        if spec.kind == "sim":
            sim = BallSimulator(
                spec.target,
                ball_hue=args.ball_hue,
                ball_saturation=args.ball_saturation,
                light=args.light,
                seed=args.seed,
            )
            stream = sim.stream()
        else:
            stream = VideoFileSource(Path(spec.target)).frames()
        world = _world_for(args, spec, sim)
        unknown = [c for c in world.background if c not in BACKGROUND_COLOURS]
        if unknown:
            raise ConfigError(
                f"{args.camera_config}: background.colors: unknown colour '{unknown[0]}'"
                f" (known: {', '.join(BACKGROUND_COLOURS)})"
            )
        config = load_pipeline_config(args.config, world)
    except (ConfigError, VideoOpenError, ValueError) as e:
        raise UserError(str(e)) from None

    pipeline = BallPipeline(config, world.camera)
    sink = None
    save = None if args.no_rerun else args.save
    if not args.no_rerun:
        recording = open_recording(
            APPLICATION_ID,
            save=save,
            connect=args.connect,
            blueprint=ball_blueprint.blueprint(),
            properties={
                "tracklens_version": __version__,
                "pipeline": args.pipeline,
                "source": str(spec),
                "seed": str(args.seed),
                "ball_hue": str(args.ball_hue) if sim is not None else "",
            },
            recording_name=f"ball on {spec}",
        )
        ball_blueprint.log_static(recording, world.camera)
        sink = RerunSink(recording, _log_ball_frame)
    tracks = TracksWriter(args.tracks_out) if args.tracks_out else None
    ball_run = BallRun(pipeline, str(spec), sink, tracks, args.frames)
    messages = replay(stream, realtime=args.realtime)
    if save is not None and save.suffix != ".rrd":
        print(f"tracklens: warning: {save} does not end in .rrd", file=sys.stderr)
    return BallSession(spec, messages, ball_run, sink, tracks, save)


def _log_ball_frame(recording, item) -> None:
    result, image, truth = item
    ball_blueprint.log_frame(recording, result, image, truth)
