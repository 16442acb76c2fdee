"""One `tracklens run`: the source, the pipeline and the outputs, wired from the CLI's arguments."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tracklens.app import __version__
from tracklens.app import health as h
from tracklens.app.config import (
    ConfigError,
    RosConfig,
    WorldConfig,
    load_pipeline_config,
    load_ros_config,
    load_world,
)
from tracklens.app.errors import UserError
from tracklens.app.health import Health
from tracklens.app.outputs.progress import Progress, counted
from tracklens.app.outputs.rerun_sink import RerunSink, open_recording
from tracklens.app.outputs.tracks_csv import TracksWriter
from tracklens.app.outputs.viewing import config_properties, report_drops, start_viewers
from tracklens.app.runs.ball import BallRun, RunSummary, SourceError, run
from tracklens.app.sources.checks import InputChecks, checked
from tracklens.app.sources.spec import SourceKind, SourceSpec, pinhole_from_sim, replay
from tracklens.app.sources.time_sanity import for_source
from tracklens.blueprints import ball as ball_blueprint
from tracklens.blueprints.items import ItemLog
from tracklens.blueprints.video import FrameLogger
from tracklens.drivers.ros2.image_limits import ImageLimits
from tracklens.drivers.sim import BALL_RADIUS_M, DEFAULT_CAMERA, DEFAULT_SCENARIO, BallSimulator
from tracklens.drivers.video import VideoFileSource, VideoOpenError
from tracklens.pipelines.ball.background import BACKGROUND_COLOURS
from tracklens.pipelines.ball.pipeline import BallPipeline

APPLICATION_ID = "tracklens"


@dataclass
class BallSession:
    spec: SourceSpec
    messages: AsyncIterator
    ball_run: BallRun
    sink: RerunSink | None
    tracks: TracksWriter | None
    save: Path | None
    live: Any = None  # the zenoh source and link, on a live run
    checks: InputChecks = field(default_factory=lambda: InputChecks(Health()))

    async def execute(self) -> RunSummary:
        try:
            return await run(self.ball_run, self.messages)
        except SourceError as e:
            raise UserError(str(e)) from None
        finally:
            finish_outputs(self, self.ball_run.summary.frames)

    def report(self, summary: RunSummary) -> None:
        states = ", ".join(f"{n} {s}" for s, n in summary.states.most_common())
        ranges = ", ".join(f"{n} {s}" for s, n in summary.ranges.most_common())
        print(
            f"tracklens: {summary.frames} frames from {self.spec} in {summary.wall_s:.1f} s "
            f"(pipeline {summary.ms_per_frame():.2f} ms/frame); {summary.detections} detections; "
            f"{states or 'no frames'}; colour {summary.hue or 'not found'}"
            + (f"; ranged from {ranges}" if ranges else "")
        )
        if summary.search_s:
            ms = sorted(1e3 * s for s in summary.search_s)
            print(
                f"tracklens: {len(ms)} colour searches off the control loop"
                f" (median {ms[len(ms) // 2]:.0f} ms, longest {ms[-1]:.0f} ms)"
            )
        if summary.skipped_frames:
            print(f"tracklens: {summary.skipped_frames} frames skipped (wrong size)")
        if summary.commands:
            print(
                f"tracklens: {summary.commands} velocity commands sent ({summary.turning} turning,"
                f" {summary.stops} stops)"
            )
        report_outputs(summary, self.live, self.sink, self.tracks, self.save, self.checks.health)


def report_outputs(
    summary: Any, live: Any, sink: Any, tracks: Any, save: Path | None, health: Health
) -> None:
    """The end of every run's report: what a live source heard, what was dropped, what was
    written and how the run ended."""
    _report_live(live)
    report_drops(sink)
    if sink is not None:
        count_viewer_losses(health, sink)
    health.print_to(sys.stdout)
    if summary.interrupted:
        print(f"tracklens: stopped by {summary.interrupted}; outputs closed cleanly")
    if tracks is not None:
        print(f"tracklens: wrote {tracks.path}")
    if save is not None:
        print(f"tracklens: wrote {save}; open it with: rerun {save}")


def _report_live(live: Any) -> None:
    if live is None or live.inbox is None:
        return
    inbox = live.inbox
    heard = ", ".join(f"{s} {n}" for s, n in sorted(inbox.received.items())) or "nothing"
    dropped = ", ".join(f"{s} {n}" for s, n in sorted(inbox.dropped.items())) or "none"
    print(f"tracklens: heard {heard}; dropped (newest frame wins) {dropped}")
    unheard = live.never_heard() if hasattr(live, "never_heard") else []
    if unheard:
        print(f"tracklens: never heard (subscribed, not one sample): {', '.join(unheard)}")


def is_live(args: argparse.Namespace, spec: SourceSpec) -> bool:
    """A robot, local devices, or a replay paced by --realtime: newest frame wins. Anything else
    (a file, a recording, the simulator unpaced) has no deadline, and its outputs lose nothing."""
    return spec.kind in ("zenoh", "devices") or bool(getattr(args, "realtime", False))


SINK_DRAIN_S = 10.0  # how long the end of a run waits for the logging thread to catch up


def count_sink_losses(health: Health, sink: Any) -> None:
    """The sink's and each viewer's drops into the health summary, once the sink has drained
    (so the summary, the sink's closing line and the printed report give the same numbers)."""
    sink.wait_idle(SINK_DRAIN_S)
    health.loss("rerun", "log items dropped: the logging thread fell behind", sink.dropped)
    health.loss("rerun", "log items that failed", sink.errors)
    count_viewer_losses(health, sink)


def count_viewer_losses(health: Health, sink: Any) -> None:
    """Each viewer's drops so far (again after the close: a viewer that never connected drops
    what was still queued for it then, and the printed summary says so)."""
    for link in getattr(sink.recording, "links", []):
        health.loss(
            f"viewer {link.url}", "items dropped: the viewer was away or fell behind", link.dropped
        )


def finish_outputs(session: Any, frames: int) -> None:
    """Count what the queues and outputs lost, log the health summary, close every output."""
    health, sink, tracks, live = session.checks.health, session.sink, session.tracks, session.live
    if live is not None and hasattr(live, "count_unheard"):
        live.count_unheard()
    if live is not None and live.inbox is not None:
        for stream, n in live.inbox.dropped.items():
            health.loss(stream, "dropped (newer ones came first)", n)
        for topic, n in getattr(getattr(live, "decoder", None), "dropped", {}).items():
            health.loss(topic, "dropped before decoding (newer ones came first)", n)
    if tracks is not None:
        health.loss(str(tracks.path), "CSV rows lost", tracks.rows_lost)
    if sink is not None:
        count_sink_losses(health, sink)
        health.log_to(sink, max(frames - 1, 0), session.checks.newest_ns)
    close_outputs(tracks, sink, live)
    if sink is not None and sink.complete is False:
        where = session.save or "the Rerun outputs"
        health.fault(
            str(where),
            h.DISK_ERROR,
            "did not finish (a full disk?): it ends early; keep what it holds with"
            f" `rerun rrd merge --continue-on-error -o FIXED.rrd {where}`",
        )


def disk_reporter(health: Health, what: Path) -> Any:
    """An output's on_error: the disk error counted and told at once on stderr."""

    def report(error: OSError) -> None:
        text = health.fault(
            str(what), h.DISK_ERROR, f"{error.strerror or error}; the run goes on without it"
        )
        if text is not None:
            print(f"tracklens: warning: {text}", file=sys.stderr)

    return report


def _world_for(
    args: argparse.Namespace, spec: SourceSpec, sim: BallSimulator | None
) -> WorldConfig:
    if args.camera_config is not None:
        return load_world(args.camera_config)
    if sim is not None:
        return WorldConfig(pinhole_from_sim(sim.camera), sim.ball_radius_m)
    if spec.kind in (SourceKind.ZENOH, SourceKind.MCAP, SourceKind.DEVICES):
        print(
            f"tracklens: note: {spec} with the simulator's camera (0.80 m, pitched 40 degrees);"
            " pass --camera-config FILE.toml for a real robot's",
            file=sys.stderr,
        )
        return WorldConfig(pinhole_from_sim(DEFAULT_CAMERA), BALL_RADIUS_M)
    return load_world(Path(__file__).parents[1] / "default_camera.toml")


def image_limits(sizes: dict[str, tuple[int, int]]) -> dict[str, ImageLimits]:
    """Per camera id, the largest image decoded: its configured (width, height) with a margin."""
    return {camera_id: ImageLimits.for_camera(w, h) for camera_id, (w, h) in sizes.items()}


def ros_streams(
    args: argparse.Namespace,
    spec: SourceSpec,
    health: Health,
    image_limits: dict[str, ImageLimits],
    pipeline: str = "ball",
) -> tuple[Any, Any, Any]:
    """For a zenoh, recorded or local-device source: (messages, the live source, the command
    port). `image_limits` (camera id -> the largest image decoded) is read at each decode: the
    caller updates it once the robot's camera is known."""
    if spec.kind == SourceKind.DEVICES:
        from tracklens.app.sources.devices import BaseCommands, DeviceSource
        from tracklens.drivers.devices import parse_device_spec

        try:
            devices = DeviceSource(parse_device_spec(spec.target), health=health)
        except ValueError as e:
            raise UserError(str(e)) from None
        commands = BaseCommands(devices.base) if devices.base is not None else None
        return devices.messages(), devices, commands
    from tracklens.app.sources.ros_graph import needed_topics
    from tracklens.app.sources.zenoh import (
        ZenohCommands,
        ZenohSource,
        check_recording,
        link_name,
        open_link,
        recorded_messages,
    )
    from tracklens.drivers.ros2.topics import Ros2Codec

    ros: RosConfig = load_ros_config(args.config)
    if getattr(args, "robot", None):  # one robot of a team: its topics under its namespace
        ros = dataclasses.replace(ros, namespace=args.robot)
    codec = Ros2Codec(ros.topics, image_limits=image_limits)
    if spec.kind == SourceKind.MCAP:
        path = Path(spec.target)
        summary = check_recording(path)
        progress = Progress(f"replaying {path}", total=summary["message_count"])
        messages = counted(recorded_messages(path, codec, health), progress)
        return replay(messages, realtime=args.realtime), None, None
    client = {"mode": "client"} if getattr(args, "team", False) else {}  # team: via the router
    link = open_link(args, ros, link_name("tracker"), **client)
    needed = needed_topics(ros.topics, pipeline)
    live = ZenohSource(link, codec, health, ros=ros, needed=needed)
    return live.messages(), live, ZenohCommands(live.link, codec)


def _robot_world(
    args: argparse.Namespace, spec: SourceSpec, world: WorldConfig, live: Any, health: Health
) -> WorldConfig:
    """The world with the camera that `--camera-info`, the robot or the recording describes."""
    from tracklens.app.sources.robot_camera import with_robot_camera

    if (
        spec.kind not in (SourceKind.ZENOH, SourceKind.MCAP)
        and getattr(args, "camera_info", None) is None
    ):
        return world
    recording = None
    if spec.kind == SourceKind.MCAP:
        from tracklens.drivers.recording import read_recording

        recording = read_recording(Path(spec.target))
    base = str(args.camera_config) if args.camera_config else "the simulator's camera"
    return with_robot_camera(
        world,
        base,
        yaml_path=getattr(args, "camera_info", None),
        recording=recording,
        live=live if spec.kind == SourceKind.ZENOH else None,
        topics=load_ros_config(args.config).topics,
        health=health,
    )


def prepare_ball_run(args: argparse.Namespace, team: Any = None) -> BallSession:
    """The ball run; `team` (app.runs.team_session.TeamMode) makes it one robot of a team."""
    health = Health()
    try:
        spec = SourceSpec.parse(args.source, args.scenario or DEFAULT_SCENARIO)
        sim = stream = messages = live = commands = None
        limits: dict[str, ImageLimits] | None = None
        if spec.kind == SourceKind.SIM:
            sim = BallSimulator(
                spec.target,
                ball_hue=args.ball_hue,
                ball_saturation=args.ball_saturation,
                light=args.light,
                seed=args.seed,
            )
            stream = sim.stream()
        elif spec.kind == SourceKind.VIDEO:
            stream = VideoFileSource(Path(spec.target)).frames()
        world = _world_for(args, spec, sim)
        unknown = [c for c in world.background if c not in BACKGROUND_COLOURS]
        if unknown:
            raise ConfigError(
                f"{args.camera_config}: background.colors: unknown colour '{unknown[0]}'"
                f" (known: {', '.join(BACKGROUND_COLOURS)})"
            )
        config = load_pipeline_config(args.config, world)
        if sim is None and stream is None:  # a robot, a recording or devices: opened last
            limits = image_limits({"ball": (world.camera.width, world.camera.height)})
            messages, live, commands = ros_streams(args, spec, health, limits)
            if team is not None:
                messages = team.messages(live, messages)
        world = _robot_world(args, spec, world, live, health)
        if limits is not None:  # the robot's own camera, once it is known
            limits.update(image_limits({"ball": (world.camera.width, world.camera.height)}))
    except (ConfigError, VideoOpenError, ValueError) as e:
        raise UserError(str(e)) from None

    pipeline = BallPipeline(config, world.camera, search_elsewhere=is_live(args, spec))
    sink = None
    save = None if args.no_rerun else args.save
    blueprint = ball_blueprint.blueprint() if team is None else team.blueprint()
    recording = open_run_recording(
        args, spec, blueprint, {"ball_hue": str(args.ball_hue) if sim else ""}
    )
    if recording is not None:
        frames = FrameLogger(args.video)
        ball_blueprint.log_static(recording, world.camera, frames, config.ball_radius_m)
        if team is not None:
            team.log_static(recording)
        sink = RerunSink(recording, ItemLog(frames), lossless=not is_live(args, spec))
    tracks = None
    if args.tracks_out:
        tracks = TracksWriter(args.tracks_out, disk_reporter(health, args.tracks_out))
    make_run = BallRun if team is None else team.make_run
    ball_run = make_run(
        pipeline, str(spec), sink, tracks, args.frames, commands=commands, health=health
    )
    if messages is None:
        assert stream is not None  # the simulator or a video file (the others gave messages)
        messages = replay(stream, realtime=args.realtime)
    checks = InputChecks(
        health, time=for_source(spec.kind, getattr(args, "clock_tolerance_ms", None))
    )
    if save is not None and save.suffix != ".rrd":
        print(f"tracklens: warning: {save} does not end in .rrd", file=sys.stderr)
    return BallSession(spec, checked(messages, checks), ball_run, sink, tracks, save, live, checks)


def close_outputs(tracks: Any, sink: RerunSink | None, live: Any = None) -> None:
    """Close the CSV, the recording (its footer) and the zenoh link, however the run ended."""
    if live is not None:
        live.close()
    if tracks is not None:
        tracks.close()
    if sink is not None:
        sink.close()


def open_run_recording(
    args: argparse.Namespace, spec: SourceSpec, blueprint: Any, properties: dict[str, str]
) -> Any:
    """The run's Rerun recording (None with --no-rerun), with the properties every run carries.

    Its outputs: --save, every --connect URL, and the --serve / --spawn child viewers."""
    if args.no_rerun:
        return None
    connect = [*(args.connect or []), *(v.grpc_url for v in start_viewers(args))]
    try:
        return _open_outputs(args, spec, blueprint, properties, connect)
    except ValueError as e:  # a --connect URL rerun does not take
        raise UserError(str(e)) from None


def _open_outputs(
    args: argparse.Namespace,
    spec: SourceSpec,
    blueprint: Any,
    properties: dict[str, str],
    connect: list[str],
) -> Any:
    return open_recording(
        APPLICATION_ID,
        save=args.save,
        stdout=getattr(args, "stdout", False),
        connect=connect,
        blueprint=blueprint,
        properties={
            "tracklens_version": __version__,
            "pipeline": args.pipeline,
            "source": str(spec),
            "scenario": spec.target if spec.kind == SourceKind.SIM else "",
            "seed": str(args.seed),
            "video": args.video,
            **config_properties(args.config, "config"),
            **config_properties(args.camera_config, "camera_config"),
            **properties,
        },
        recording_name=f"tracklens {args.pipeline} on {spec}",
    )
